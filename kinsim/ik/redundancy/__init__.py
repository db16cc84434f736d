"""Redundancy: 7-joint arms as families of closed forms over their self-motion.

Modules:

- ``redundant``: one joint parameterises the self-motion; each value a 6-joint closed form
"""
