"""CLI commands, one module per concept; each defines ``register(app)``."""
