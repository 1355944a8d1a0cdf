"""Benchmark of the robustness engine and of the online talon run, in physics steps (issues 5, 11).

Run it as ``scripts/bench.py`` (or ``python -m talon.bench``); its modules:

* :mod:`.config`: the settings of a run (:class:`~.config.Config`) and the shared helpers;
* :mod:`.clock`: the unit, ``mj_step`` of the soft-contact talon scene (:class:`~.clock.MjStepClock`);
* :mod:`.timing`: :func:`~.timing.timeit`, each sample paired with one of the unit;
* :mod:`.grasps`: the talon's grasp and the seeded random grasps;
* :mod:`.measures`: CR, PCR, PGR and analyze timed on one grasp, the exhaustive baseline, profiles;
* :mod:`.scaling`: PGR on the random grasps, each in a child process with a cap;
* :mod:`.realtime`: the monitored step of ``paper-disturbances`` in a subprocess;
* :mod:`.memory`: the resident set size and its growth over a long ``hold`` run;
* :mod:`.startup`: the start of a first run (empty numba cache) and of a later one, in subprocesses;
* :mod:`.compare`: the monitored step of two source trees, interleaved in one process;
* :mod:`.machine`: the machine and the git state; :mod:`.targets` (data: ``targets.toml``);
* :mod:`.report`, :mod:`.jsonio`, :mod:`.table`: the JSON report and the table; :mod:`.cli`: the command;
* :mod:`.floors`: where the unmet targets have their floor (``scripts/floors.py``).

Every cost is also reported in **physics steps**: over the wall time of one ``mujoco.mj_step`` of
the settled talon scene with MuJoCo's soft contacts (:data:`MJSTEP_SCENE`), timed beside it. Ratios
measured in one process travel between machines better than microseconds; the targets are checked
on the ``*_steps`` keys (and on the speed-up, the factored fraction and the memory growth), the
microseconds stay as information. "Beside" matters: on a shared 2-core machine the speed of both
drifts twofold within seconds (from one process to the next, and the same in every MjData of a
process), so each timed sample of a figure is paired with one sample of the
unit timed just before it and the figure in steps is the median of those ratios (``steps_paired``
lists them; the scenario's and the random grasps' subprocesses time the unit themselves).
``mj_step_us``, the run's median of the unit, divides the figures that are not paired.

Measures in one run, with warm-up and medians over many repetitions:

* ``mj_step_us``: the unit (see above), sampled at the start and at the end of the run;

* ``cr_talon_us``, ``pcr_talon_us``, ``pgr_talon_us``, ``analyze_talon_us``: one call of
  ``rb.contact_robustness(snap)`` etc. on the settled simulator's talon grasp
  (``TalonSim().settle(...)`` then ``.snapshot()``), preparation (G, K, G_K^R, E) included;
  the same on the reconstructed paper grasp (``*_paper_us``);
* ``naive_pgr_talon_us``: the same PGR by solving all ``3^n`` states one by one with the conic
  solver (``method="exhaustive"``, the GraspIt!-style baseline), the speed-up and the agreement;
* ``pgr_scaling``: PGR time and states solved on seeded random grasps of 4..12 contacts with
  1..3 controllable joints, plus a pruned == exhaustive check on the small ones;
* ``realtime_factor``, ``peak_rss_mb``, ``monitor_step_us``, ``recorder_step_us``:
  ``paper-disturbances`` with CR, PCR and PGR at every 1 ms step and a Rerun recording, in a
  subprocess of its own (wall time per step, and the part of it spent in the recorder's methods;
  ``recorder_close_step_us``: its close, the last flush, per step);
* ``rss_growth_mb_per_sim_min`` (full run only): ``hold`` for 10 simulated minutes with the measures
  every 10 ms, in a subprocess; the slope of its resident set size over simulated time after the
  first simulated minute;
* ``cold_start_s``, ``warm_start_s`` (full run only, or alone with ``--startup``): ``talon run hold
  --duration 0.05 --no-progress`` in a subprocess with an empty ``NUMBA_CACHE_DIR``, then again
  with the cache it filled: wall time to the first step, with their CPU time, peak RSS and the
  cold run's longest silence on stderr (:mod:`.startup`);
* ``pgr_n12_factored_fraction``: the largest fraction of the ``3^12`` states whose ``G K G^T`` the
  search factored, over the 12-contact random grasps (``PGRResult.states_factored``).

The table goes to stdout, progress to stderr, JSON to ``--json PATH`` (``-`` for stdout).
Exit status 0 whether or not the targets are met (it is a measurement); 2 on bad arguments.

Usage::

    .venv/bin/python scripts/bench.py --json bench.json
    .venv/bin/python scripts/bench.py --quick            # < 1 min, for development
    .venv/bin/python scripts/bench.py --profile pgr      # where the time of one measure goes
"""
