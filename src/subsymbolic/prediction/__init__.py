"""prediction layer."""
