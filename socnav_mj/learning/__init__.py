"""Imitation learning and deep V-learning (CrowdNav's schedule, SPEC section 6)."""
