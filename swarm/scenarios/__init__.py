"""Scenario files shipped with swarm, loadable by name with ``swarm.load_scenario(name)``:
the navigation environments (``nav_*``) and Beckers' 1994 arena (``beckers1994``)."""
