"""Scene format (JSON) and seeded scene generators."""
