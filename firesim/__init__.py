"""Disaster response: buildings burn, responders move as pymunk bodies, a market allocates them."""
