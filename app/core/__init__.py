"""Settings and cross-cutting pieces of the service."""
