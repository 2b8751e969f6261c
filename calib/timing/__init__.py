"""Timing of a measurement: the display's measured response, the settle waits, the order.

``latency`` measures the update delay and the response; ``settle`` turns it into a wait per
jump; ``order`` walks the patches so that big jumps are rare.
"""
