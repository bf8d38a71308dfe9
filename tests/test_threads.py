"""The default thread count leaves busy cores alone (a numba thread on a busy core stalls every step)."""

import itertools

import numba

from chuteflow import Config, Simulation, simulation, threads


def test_idle_cores_counts_the_cores_that_were_idle(monkeypatch):
    samples = itertools.chain([{0: (100, 200), 1: (100, 200)}, {0: (195, 300), 1: (110, 300)}])
    monkeypatch.setattr(threads, "_cpu_times", lambda: next(samples))
    monkeypatch.setattr(threads, "usable_cores", lambda: {0, 1})
    assert threads.idle_cores(sample=0.0) == 1  # core 0 idle 95 % of the sample, core 1 10 %
    samples = itertools.chain([{0: (0, 100), 1: (0, 100)}, {0: (5, 200), 1: (1, 200)}])
    assert threads.idle_cores(sample=0.0) == 1  # never fewer than one
    assert threads.idle_cores.__defaults__ == (threads.SAMPLE_S,)


def test_default_threads_follow_the_idle_cores(monkeypatch):
    cfg = Config.from_dict({"particles": {"per_area": 40.0}})  # 4,000 spheres: 4 threads' worth
    try:
        monkeypatch.setattr(simulation, "idle_cores", lambda: 1)
        Simulation(cfg)
        assert numba.get_num_threads() == 1
        if numba.config.NUMBA_NUM_THREADS >= 2:
            monkeypatch.setattr(simulation, "idle_cores", lambda: 2)
            Simulation(cfg)
            assert numba.get_num_threads() == 2
            Simulation(Config.from_dict({"particles": {"per_area": 40.0}, "run": {"threads": 1}}))
            assert numba.get_num_threads() == 1  # run.threads decides
            monkeypatch.setattr(simulation, "idle_cores", lambda: 2)
            Simulation(Config.from_dict({"particles": {"per_area": 10.0}}))
            assert numba.get_num_threads() == 1  # 1,000 spheres: one thread's worth (threads.SPHERES_PER_THREAD)
    finally:
        numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
