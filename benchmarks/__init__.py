"""Measured figures of hb_drake: each benchmark reports ratios measured within one run."""
