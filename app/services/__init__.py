"""Adapters between the wire and the domain: conversions, the planning pool, jobs."""
