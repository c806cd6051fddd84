"""Wire models: the request and response bodies of the API (pydantic)."""
