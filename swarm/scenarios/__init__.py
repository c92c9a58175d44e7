"""Scenario files shipped with swarm: the navigation environments of SPEC §3."""
