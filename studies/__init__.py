"""The project's comparative studies: one script per question, each a readable methods section.

Each study module is registered under the ``swarm.studies`` entry points (setup.cfg)
and found through ``swarm.study`` (``swarm study NAME``). Every module has
``main(out, runs=, seed=, smoke=, opts=, ...)``, ``summarize(out)``, ``plot(out)``
and ``group_scenario(config, group)``; the choices a study offers
(``controllers``, ``overrides``, ``params``) are keyword arguments of its ``main``.
"""
