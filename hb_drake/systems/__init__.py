"""Drake LeafSystems of the runtime (named ports, state in the Context)."""
