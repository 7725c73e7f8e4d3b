"""Configuration: the schema of every tunable and the loader that checks a
user's file against it."""
