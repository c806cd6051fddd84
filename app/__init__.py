"""The service layer: command-line entry point (and, later, the FastAPI app and job worker)."""
