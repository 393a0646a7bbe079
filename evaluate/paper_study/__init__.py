"""The paper's experiments reproduced (Kanazawa, Sato, Morita, "Obstacle-aware Autonomous Flipper
Control Method Based on Terrain Geometry", section 3) with the reference controller.

A client of the library: it builds suites, runs them with :func:`crawler_gym.evaluation.evaluate`,
traces episodes through the env's public :attr:`~crawler_gym.envs.CrawlerEnv.sim` and writes a
report. One command, ``python -m evaluate.paper_study`` (:mod:`evaluate.paper_study.cli`), regenerates everything
under ``evaluate/paper/``: ``RESULTS.md`` (ours beside the paper), ``results.json``,
``fig5_step45.png`` (the paper's Fig. 5 for task (a) at 45 deg) and ``fig_step_sweep.png``.

Tasks (the suite ``paper.yaml`` among the built-in suites is written by
:func:`evaluate.paper_study.suite.write_paper_suite`):

* (a) a 0.30 m step up at approach angles 0-60 deg in 5 deg steps, its right side met first as in
  the paper's Fig. 5; ``seeds`` levels per angle (the level seed sets the speed, 0.2-0.4 m/s, and
  the free run-up, 0.8-1.2 m).
* (b) turning close to a wall: corridors 0.7-1.0 m wide with one 90 deg, two 60 deg or three 45 deg
  turns, no step inside; flipper-wall contacts counted (``info["flipper_collisions"]``).
* (c) slopes of 10-35 deg approached from the side: ``approach_deg`` 80, the slope family's
  maximum (at 90 the robot would drive along the ramp's foot and never enter it; at 80 its roll on
  the ramp is atan(tan(i) sin 80 deg), 98 % of the incline).
* (d) irregular steps from the side: fields of random blocks 0.10-0.30 m tall with the block grid
  turned 45 deg against the heading (the random_steps family's maximum).

Besides the reference controller the same suite runs the ``synced`` baseline (the paper's pipeline
on the centre line, left = right: what the paper improves on) and, on task (a), variants of the
controller's two readings of the paper that matter (``horizon_s``, ``skeleton_plane``) and of the
robot's numbers (friction, mass, flipper speed), to say why the simulator disagrees where it does.

Modules by job: :mod:`.suite` (cases, seeds, the YAML), :mod:`.variants` (what runs),
:mod:`.summary` (per-case outcomes, the failure boundary), :mod:`.trace` (Fig. 5's traced episodes,
a drive measurement), :mod:`.figures`, :mod:`.report` (``RESULTS.md`` from
``templates/RESULTS.md``), :mod:`.reproduce` (all of it), :mod:`.cli`.
"""
