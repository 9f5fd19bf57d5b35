"""Controllers (called once per wing cycle) and control allocation."""
