"""How a stream problem is solved."""
