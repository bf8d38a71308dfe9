"""The Verlet half list against brute force, and the blocks that make force sums thread-independent."""

import numba
import numpy as np
import pytest

from chuteflow import Config, Simulation, neighbors


def _brute(pos, rad, frozen, skin, lx, ly):
    pairs = set()
    n = pos.shape[0]
    for i in range(n):
        d = pos - pos[i]
        d[:, 0] -= lx * np.rint(d[:, 0] / lx)
        if ly < np.inf:
            d[:, 1] -= ly * np.rint(d[:, 1] / ly)
        r = np.sqrt((d * d).sum(axis=1))
        for j in np.nonzero(r < rad[i] + rad + skin)[0]:
            if j > i and not (frozen[i] and frozen[j]):
                pairs.add((i, int(j)))
    return pairs


@pytest.mark.parametrize("skin", [0.1, 1.5])  # 1.5 d: rows longer than the scan's first capacity of 16
def test_half_list_equals_brute_force(rng, skin):
    n, lx, ly = 400, 6.0, 5.0
    pos = rng.uniform([0, 0, 0.5], [lx, ly, 8.0], (n, 3))
    rad = np.full(n, 0.5)
    frozen = pos[:, 2] < 1.0
    pl, _ = neighbors.build(pos, rad, frozen, skin, lx, ly, 3)
    found = set(zip(pl.pair_i.tolist(), pl.pair_j.tolist(), strict=True))
    assert found == _brute(pos, rad, frozen, skin, lx, ly)
    assert len(found) == pl.size  # no duplicates
    # rows sorted by the gap |x_j - x_i| - r_i - r_j (touching pairs first)
    d = pos[pl.pair_j] - pos[pl.pair_i]
    d[:, 0] -= lx * np.rint(d[:, 0] / lx)
    d[:, 1] -= ly * np.rint(d[:, 1] / ly)
    gaps = np.sqrt((d * d).sum(axis=1)) - rad[pl.pair_i] - rad[pl.pair_j]
    assert all(np.all(np.diff(g) >= -1e-6) for g in np.split(gaps, pl.row_start[1:-1]))  # float32 keys
    row_start, _, pair_j, gap, _ = neighbors._half_pairs(pos, rad, frozen, skin, lx, ly)  # the build's own gaps
    np.testing.assert_array_equal(pair_j, pl.pair_j)
    assert all(np.all(np.diff(g) >= 0) for g in np.split(gap, row_start[1:-1]))  # stored gaps ascending
    np.testing.assert_allclose(gap, gaps, rtol=1e-6, atol=1e-6)
    if skin > 1:
        assert np.diff(pl.row_start).max() > 16


@pytest.mark.parametrize("ly", [5.0, np.inf])
def test_per_sphere_skins_list_every_pair_within_the_mean_of_its_two(rng, ly):
    """Skins of their own (neighbors.adaptive): pair (i, j) is listed iff |r| < r_i + r_j + (s_i + s_j) / 2, as
    brute force finds it, each once, whichever sphere's scan finds it; one skin for all gives the scalar's list."""
    n, lx = 400, 6.0
    pos = rng.uniform([0, 0, 0.5], [lx, 5.0, 8.0], (n, 3))
    rad = rng.uniform(0.35, 0.5, n)
    frozen = pos[:, 2] < 1.0
    skins = rng.uniform(0.02, 0.8, n)
    pl, _ = neighbors.build(pos, rad, frozen, skins, lx, ly, 3)
    found = set(zip(pl.pair_i.tolist(), pl.pair_j.tolist(), strict=True))
    assert len(found) == pl.size
    want = set()
    for i, j in _brute(pos, rad, frozen, 0.8, lx, ly):  # candidates within the widest skin
        d = pos[j] - pos[i]
        d[0] -= lx * np.rint(d[0] / lx)
        if ly < np.inf:
            d[1] -= ly * np.rint(d[1] / ly)
        if np.sqrt((d * d).sum()) < rad[i] + rad[j] + 0.5 * (skins[i] + skins[j]):
            want.add((i, j))
    assert found == want and len(want) > n
    one = neighbors.build(pos, rad, frozen, np.full(n, 0.3), lx, ly, 3)[0]
    scalar = neighbors.build(pos, rad, frozen, 0.3, lx, ly, 3)[0]
    assert np.array_equal(one.pair_j, scalar.pair_j) and np.array_equal(one.row_start, scalar.row_start)


@pytest.mark.parametrize(("lx", "ly", "grid"), [(2.6, 2.6, (2, 2)), (3.9, 2.6, (3, 2)), (5.2, 3.9, (4, 3)),
                                               (9.1, 7.8, (7, 6)), (3.9, np.inf, (3, 4)), (9.1, np.inf, (7, 4))])
def test_the_half_stencil_finds_every_pair_once_on_any_grid(rng, lx, ly, grid):
    """The scan visits the forward half of each sphere's stencil: on grids of 2, 3 and more periodic cells in
    x and y (with 2 the next cell is also the previous one) and with y between walls, polydisperse and with
    frozen spheres, the list is brute force's, each pair once, in rows by the lower index."""
    n = 250
    width = 6.0 if ly == np.inf else ly
    pos = rng.uniform([0, 0, 0.0], [lx, width, 7.0], (n, 3))
    rad = rng.uniform(0.3, 0.55, n)
    frozen = pos[:, 2] < 1.0
    skin = 0.2
    assert neighbors._cell_list(pos, 2 * rad.max() + skin, lx, ly)[3:5] == grid  # cells in x and y
    pl, _ = neighbors.build(pos, rad, frozen, skin, lx, ly, 3)
    found = list(zip(pl.pair_i.tolist(), pl.pair_j.tolist(), strict=True))
    assert len(set(found)) == len(found) == pl.size
    assert set(found) == _brute(pos, rad, frozen, skin, lx, ly)
    assert np.all(pl.pair_i < pl.pair_j) and np.all(np.diff(pl.pair_i) >= 0)
    np.testing.assert_array_equal(pl.row_start, np.searchsorted(pl.pair_i, np.arange(n + 1)))


@pytest.mark.parametrize("ny", [2, 7])  # y between walls: 2 cells (no stencil wrap) or several
def test_an_aperiodic_y_lists_no_pair_across_it(rng, ny):
    """y of period inf (side walls): the list equals brute force without an image in y, so spheres near
    y = 0 and y = W are not paired, positions are not wrapped in y, and spheres beyond the extent still pair."""
    n, lx, w = 300, 6.0, float(ny) * 1.05
    pos = rng.uniform([0, 0.5, 0.5], [lx, w - 0.5, 8.0], (n, 3))
    pos[:3, 1] = [0.5, w - 0.5, -0.4]  # two on the walls and one pushed past y = 0
    rad = np.full(n, 0.5)
    frozen = np.zeros(n, bool)
    pl, _ = neighbors.build(pos, rad, frozen, 0.1, lx, np.inf, 3)
    found = set(zip(pl.pair_i.tolist(), pl.pair_j.tolist(), strict=True))
    assert found == _brute(pos, rad, frozen, 0.1, lx, np.inf) and len(found) == pl.size
    assert not np.any(np.abs(pos[pl.pair_j, 1] - pos[pl.pair_i, 1]) > 1.1)  # none reaches across y
    image = np.zeros((n, 2), dtype=np.int64)
    moved = pos.copy()
    moved[:, 0] += lx
    neighbors.wrap_positions(moved, image, lx, np.inf)
    np.testing.assert_array_equal(moved[:, 1], pos[:, 1])
    assert np.all(image[:, 1] == 0) and np.all(image[:, 0] == 1)


def test_blocks_and_cross_slots_cover_every_pair_once(rng, monkeypatch):
    monkeypatch.setattr(neighbors, "BLOCK_MIN", 20)
    monkeypatch.setattr(neighbors, "BLOCK_LAYERS", 1)
    n, lx, ly = 600, 8.0, 8.0
    pos = rng.uniform([0, 0, 0.5], [lx, ly, 12.0], (n, 3))
    order = neighbors.spatial_order(pos, np.full(n, 0.5), 0.1, lx, ly, 2)
    pos = pos[order]
    pl, sp = neighbors.build(pos, np.full(n, 0.5), np.zeros(n, bool), 0.1, lx, ly, 3, axis=2)
    nb = sp.block_start.size - 1
    assert nb > 4 and sp.block_start[0] == 0 and sp.block_start[-1] == n
    assert np.all(np.diff(sp.block_start) >= 0)
    # cross pairs: j beyond the end of i's block; each has one slot, received by j, in slot order
    block_of = np.searchsorted(sp.block_start, np.arange(n), side="right") - 1
    cross = block_of[pl.pair_j] != block_of[pl.pair_i]
    assert 0 < cross.sum() == sp.cross_size < pl.size
    assert np.all(pl.pair_j[cross] >= sp.block_start[block_of[pl.pair_i[cross]] + 1])
    # j's slots: the accumulator rows n + cross_target_start[j] ... n + cross_target_start[j + 1] - 1, in pair order
    assert sp.acc.shape == (n + sp.cross_size, 8)
    np.testing.assert_array_equal(sp.pair_dest[~cross], pl.pair_j[~cross])  # within a block: row j
    dest = sp.pair_dest[cross] - n
    assert sorted(dest.tolist()) == list(range(sp.cross_size))  # one slot per cross pair
    targets = pl.pair_j[cross]
    for a in range(n):
        lo, hi = sp.cross_target_start[a], sp.cross_target_start[a + 1]
        assert dest[targets == a].tolist() == list(range(lo, hi))  # a's slots, in pair order

def _blocked_run(threads, monkeypatch, steps=1500):
    """A 300-sphere chute cut into ~10 blocks (the defaults would give one), sorted every 3 rebuilds."""
    monkeypatch.setattr(neighbors, "BLOCK_MIN", 24)
    monkeypatch.setattr(neighbors, "BLOCK_LAYERS", 1)
    monkeypatch.setattr(Simulation, "SORT_MIN", 0)
    monkeypatch.setattr(Simulation, "SORT_EVERY", 3)
    cfg = Config.from_dict({"particles": {"per_area": 3.0}, "init": {"seed": 3}, "run": {"threads": threads}})
    sim = Simulation(cfg)
    sim.run(steps=steps)
    return sim


def test_many_blocks_bit_identical_on_1_2_and_3_threads(monkeypatch):
    if numba.config.NUMBA_NUM_THREADS < 2:
        pytest.skip("needs 2 numba threads")
    runs = [_blocked_run(t, monkeypatch) for t in (1, 2, min(3, numba.config.NUMBA_NUM_THREADS))]
    numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
    a = runs[0]
    assert a.plan.block_start.size - 1 >= 4 and a.plan.cross_size > 0
    assert a.contact_count() > 0
    for b in runs[1:]:
        for name in ("pos", "vel", "omg", "quat", "force", "torque", "energy"):
            assert np.array_equal(getattr(a, name), getattr(b, name)), name
        assert np.array_equal(a.pairs.history, b.pairs.history)


def test_blocks_change_only_the_summation_order(monkeypatch):
    """Many blocks (cross slots in use) against one block: the same physics to round-off."""
    a = _blocked_run(1, monkeypatch, steps=800)
    monkeypatch.setattr(neighbors, "BLOCK_MIN", 10**9)
    b = Simulation(a.config)
    b.run(steps=800)
    assert a.plan.block_start.size - 1 >= 4 and b.plan.block_start.size == 2
    sa, sb = a.state, b.state
    np.testing.assert_allclose(sa.positions, sb.positions, rtol=0, atol=1e-9)
    scale = np.abs(sb.velocities).max()
    np.testing.assert_allclose(sa.velocities, sb.velocities, rtol=0, atol=1e-6 * scale)
    assert a.contact_count() == b.contact_count() > 0


def test_energy_balance_holds_with_cross_slots(monkeypatch):
    """Dissipation shares of cross pairs reach the right spheres: work by gravity = change of kinetic and
    stored energy + normal and tangential dissipation, on a bed cut into many blocks over a frozen base."""
    monkeypatch.setattr(neighbors, "BLOCK_MIN", 40)
    monkeypatch.setattr(neighbors, "BLOCK_LAYERS", 1)
    sim = Simulation(Config.from_dict({"particles": {"per_area": 12.0}, "base": {"kind": "frozen"},
                                       "init": {"seed": 1}}))

    def total(s):
        kt, kr = s.kinetic_energy()
        en, et = s.stored_energy()
        return kt + kr + en + et

    e0, w0 = total(sim), sim.energy.sum(axis=0).copy()
    sim.run(duration=0.1)
    w = sim.energy.sum(axis=0) - w0
    assert sim.plan.block_start.size - 1 >= 8 and sim.plan.cross_size > 0
    assert w[1] > 0.1 * w[0] and w[2] > 0.1 * w[0]  # both kinds of loss at work
    residual = (total(sim) - e0) - (w[0] - w[1] - w[2])
    assert abs(residual) < 1e-4 * w[0]  # leap-frog's O(dt^2) error at t_c/100: measured 2.5e-6


def test_full_list_within_cutoff_equals_brute_force(rng):
    n, lx, ly, cut = 300, 5.0, 4.0, 1.3
    pos = rng.uniform([0, 0, 0], [lx, ly, 6.0], (n, 3))
    start, nbr = neighbors.within(pos, cut, lx, ly)
    half = _brute(pos, np.zeros(n), np.zeros(n, bool), cut, lx, ly)
    for a in range(n):
        row = nbr[start[a]:start[a + 1]]
        assert np.all(np.diff(row) > 0)
        expected = sorted([j for i, j in half if i == a] + [i for i, j in half if j == a])
        assert row.tolist() == expected


@pytest.mark.parametrize("skin", [0.1, 1.5])
def test_the_serial_and_parallel_scans_list_the_same_pairs(rng, skin):
    """On one thread the list is built by the scans' serial builds (builds.threaded), on more by the parallel
    kernels themselves: the same table, array for array."""
    if numba.config.NUMBA_NUM_THREADS < 2:
        pytest.skip("needs 2 numba threads")
    n, lx, ly = 400, 6.0, 5.0
    pos = rng.uniform([0, 0, 0.5], [lx, ly, 8.0], (n, 3))
    rad = np.full(n, 0.5)
    frozen = pos[:, 2] < 1.0
    skins = np.full(n, skin)
    tables = []
    try:
        for threads in (1, 2):
            numba.set_num_threads(threads)
            kernel = neighbors.threaded(neighbors._scan)
            assert (kernel is neighbors._scan) == (threads > 1)
            first, _ = neighbors.build(pos, rad, frozen, skins, lx, ly, 3)
            first.history[:] = np.random.default_rng(7).uniform(size=first.history.shape)  # the same in both
            first.touch[:] = 1
            tables.append(neighbors.build(pos + 0.01, rad, frozen, skins, lx, ly, 3, first)[0])
    finally:
        numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
    for name in ("row_start", "pair_i", "pair_j", "history", "touch"):
        np.testing.assert_array_equal(getattr(tables[0], name), getattr(tables[1], name), err_msg=name)
    assert tables[0].history.any()  # the transfer carried histories


def test_a_run_and_the_order_analysis_share_one_build_of_the_scan():
    """A sphere's skins and within()'s one cutoff reach the scan as the same array type (a read-only view of
    the run's skins was typed apart, and the scan compiled a second time in every run)."""
    from chuteflow.measure.order import Steinhardt

    sim = Simulation(Config.from_dict({"particles": {"per_area": 3.0}}))
    Steinhardt(1.5 * sim.params.diameter).compute(sim.pos, (sim.params.length, sim.params.period_y))
    assert len(neighbors.threaded(neighbors._scan).signatures) == 1
