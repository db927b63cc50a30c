"""Model-based control pieces used by the model-based striker: stance gains, strike planning."""
