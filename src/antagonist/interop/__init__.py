"""Exchange with other tools: models and data in the formats other software reads."""
