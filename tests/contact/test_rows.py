"""The laws' parameter rows (``contact.rows``): each law's row holds its declared names in their order, fits
the kernels' widths, and the kernels read every name at its declared index.

Parametrised over ``contact.registry``: a law added there gets these tests.  The kernels' reads are checked
in their source (``dispatch``, ``forces``, ``gpu.kernels``): no column of a parameter row by a number, and
every read passed to a law names, by its index constant, the argument it is passed as.
"""

import ast
import inspect
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from chuteflow.contact import dispatch, hertz, linear, registry, rolling, rows, walton, walton_braun

LAWS = [(kind, name, law) for kind, table in (("normal", registry.NORMAL), ("tangential", registry.TANGENTIAL),
                                              ("rolling", registry.ROLLING)) for name, law in table.items()]
WIDTH = {"normal": rows.NORMAL_WIDTH, "tangential": rows.TANGENTIAL_WIDTH, "rolling": rows.ROLLING_WIDTH}
#: each law's module, the functions the kernels call with its row, and where its columns start in the row the
#: kernels read (the rolling law's after the tangential law's)
MODULE = {"walton-braun": walton_braun, "linear": linear, "hertz": hertz, "walton": walton,
          "linear-history": linear, "mindlin": hertz, "none": rolling, "sds": rolling}
OFFSET = {"normal": 0, "tangential": 0, "rolling": rows.ROLLING_OFFSET}
#: a species whose every field differs from the others, and the value each law's parameter takes from it
SPECIES = SimpleNamespace(k_load=3.0, k_unload=5.0, k_tangential=7.0, friction=0.4, gamma=0.3, damping_normal=11.0,
                          damping_tangential=13.0, restitution=0.8, k_rolling=17.0, rolling_friction=0.1,
                          damping_rolling=19.0, damping_kind="viscoelastic")
S = SPECIES
WANT = {
    "walton-braun": {"k_load": S.k_load, "k_unload": S.k_unload, "loss": 1.0 - S.k_load / S.k_unload},
    "linear": {"k_n": S.k_load, "gamma_n": S.damping_normal},
    "hertz": {"k_h": S.k_load, "damp": S.damping_normal, "kind": hertz.VISCOELASTIC},
    "walton": {"k0": S.k_tangential, "friction": S.friction, "gamma": S.gamma},
    "linear-history": {"k_t": S.k_tangential, "friction": S.friction, "gamma_t": S.damping_tangential,
                       "gamma_per_k": S.damping_tangential / S.k_tangential},
    "mindlin": {"k_t": S.k_tangential, "friction": S.friction, "x_t": S.damping_tangential},
    "none": {},
    "sds": {"k_r": S.k_rolling, "mu_r": S.rolling_friction, "gamma_r": S.damping_rolling,
            "gamma_per_k": S.damping_rolling / S.k_rolling},
}
KERNELS = [Path(dispatch.__file__), Path(dispatch.__file__).parents[1] / "forces.py",
           Path(dispatch.__file__).parents[1] / "gpu" / "kernels.py"]
#: the names the kernels give a parameter row or a tuple copied from one
ROW_NAMES = {"pn", "pt", "params", "pn1", "pt1", "pt8"}


@pytest.mark.parametrize("kind, name, law", LAWS, ids=[n for _, n, _ in LAWS])
def test_each_row_holds_its_declared_names_in_order_and_fits_the_kernels(kind, name, law):
    names = law.parameter_names
    assert len(set(names)) == len(names) and len(names) <= WIDTH[kind]
    assert set(names) == set(WANT[name])
    row = np.asarray(law.parameters(SPECIES), dtype=float)
    assert row.shape == (WIDTH[kind],)
    np.testing.assert_array_equal(row, [WANT[name][n] for n in names] + [0.0] * (WIDTH[kind] - len(names)))
    # each name's index constant (its name in capitals) is its place in the row the kernels read
    module = MODULE[name]
    for c, n in enumerate(names):
        assert getattr(module, n.upper()) == OFFSET[kind] + c, n
    # the force function the kernels call takes the parameters first, in the row's order, by these names
    if law.force is not None:
        args = list(inspect.signature(law.force.py_func).parameters)
        assert tuple(args[:len(names)]) == names


def test_the_kernels_widths_and_the_rows_copies():
    assert rows.ROLLING_OFFSET == rows.TANGENTIAL_WIDTH
    assert len(rows.normal(np.zeros((2, rows.NORMAL_WIDTH)), 1)) == rows.NORMAL_WIDTH
    assert len(rows.tangential(np.zeros((2, rows.TANGENTIAL_WIDTH)), 1)) == rows.TANGENTIAL_WIDTH
    pt = np.arange(2 * (rows.TANGENTIAL_WIDTH + rows.ROLLING_WIDTH), dtype=float).reshape(2, -1)
    assert rows.tangential_rolling(pt, 1) == tuple(pt[1])
    assert rows.tangential(pt, 1) == tuple(pt[1, :rows.TANGENTIAL_WIDTH])
    for normal, tangential in registry.PAIRS:
        for r in registry.ROLLING:
            pn, pt = registry.get_model(normal, tangential, r).parameters(SPECIES)
            assert pn.shape == (rows.NORMAL_WIDTH,) and pt.shape == (rows.TANGENTIAL_WIDTH + rows.ROLLING_WIDTH,)
    with pytest.raises(ValueError):
        rows.row(("a", "b"), 4, a=1.0)
    with pytest.raises(ValueError):
        rows.row(("a", "b"), 1, a=1.0, b=2.0)


def _column(index):
    """The column index of a subscript (the last of a tuple index: the first is the species row)."""
    return index.elts[-1] if isinstance(index, ast.Tuple) else index


@pytest.mark.parametrize("path", KERNELS, ids=lambda p: p.name)
def test_no_kernel_reads_a_parameter_by_its_position(path):
    """Every column of a row is read by a law's name for it: no number (``pn[0]``, ``pt[s, 4]``)."""
    tree = ast.parse(path.read_text())
    found = [node for node in ast.walk(tree) if isinstance(node, ast.Subscript) and
             isinstance(node.value, ast.Name) and node.value.id in ROW_NAMES]
    assert found or path.name == "kernels.py"  # (the GPU kernel copies its rows with contact.rows)
    positional = [f"{path.name}:{n.lineno} {ast.unparse(n)}" for n in found
                  if isinstance(_column(n.slice), ast.Constant)]
    assert positional == []


@pytest.mark.parametrize("path", KERNELS, ids=lambda p: p.name)
def test_every_read_is_the_argument_its_name_says(path):
    """A row read as ``module.NAME`` is passed to ``module``'s function as its argument ``name``, and
    ``module.NAME`` is that name's index; the specialised kernels, which hold the values in variables first,
    read only declared names."""
    modules = {m.__name__.rsplit(".", 1)[1]: m for m in set(MODULE.values())}
    declared = {m: {n for attr, names in vars(mod).items() if attr.endswith("PARAMETERS") for n in names}
                for m, mod in modules.items()}
    tree = ast.parse(path.read_text())
    reads = 0
    for node in ast.walk(tree):
        if isinstance(node, ast.Subscript) and isinstance(node.value, ast.Name) and node.value.id in ROW_NAMES:
            col = _column(node.slice)
            if isinstance(col, ast.Attribute) and isinstance(col.value, ast.Name):
                assert col.value.id in modules and col.attr.lower() in declared[col.value.id], ast.unparse(node)
        if not (isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute)
                and isinstance(node.func.value, ast.Name) and node.func.value.id in modules):
            continue
        module = modules[node.func.value.id]
        function = getattr(module, node.func.attr)
        args = list(inspect.signature(getattr(function, "py_func", function)).parameters)
        for position, arg in enumerate(node.args):
            if not (isinstance(arg, ast.Subscript) and isinstance(arg.value, ast.Name) and arg.value.id in ROW_NAMES):
                continue
            col = _column(arg.slice)
            assert isinstance(col, ast.Attribute) and col.value.id == node.func.value.id, ast.unparse(node)
            assert col.attr.lower() == args[position], f"{path.name}:{node.lineno} {ast.unparse(arg)}"
            names = next(v for k, v in vars(module).items() if k.endswith("PARAMETERS") and args[position] in v)
            offset = rows.ROLLING_OFFSET if names is rolling.SDS_PARAMETERS else 0
            assert getattr(module, col.attr) == offset + names.index(args[position])
            reads += 1
    assert reads > 0 or path.name != "dispatch.py"


@pytest.mark.parametrize("normal, tangential", registry.PAIRS)
def test_the_kernels_read_no_column_past_a_laws_names(normal, tangential):
    """One contact through ``dispatch`` (with rolling resistance), its rows' unused columns NaN: the force,
    torques, losses and history are those of the rows padded with zeros, and finite."""
    model = registry.get_model(normal, tangential, "sds")
    sp = SimpleNamespace(**{**vars(SPECIES), "k_load": 1e3 if normal != "hertz" else 1e7, "k_unload": 2e3,
                            "k_tangential": 300.0 if normal != "hertz" else 1e7, "damping_normal": 0.1,
                            "damping_tangential": 0.2, "damping_kind": "tsuji"})
    pn, pt = model.parameters(sp)
    pn_nan, pt_nan = pn.copy(), pt.copy()
    pn_nan[len(model.normal.parameter_names):] = np.nan
    pt_nan[len(model.tangential.parameter_names):rows.TANGENTIAL_WIDTH] = np.nan
    pt_nan[rows.ROLLING_OFFSET + len(model.rolling.parameter_names):] = np.nan

    def once(pn, pt):
        hist = np.zeros((1, model.history))
        hist[0, model.normal.history:model.normal.history + 3] = (1e-7, -2e-7, 0.5e-7)  # a loaded spring
        k = np.array([0.6, 0.0, 0.8])
        f = dispatch.contact(model.normal.id, model.tangential.id, model.normal.history, tuple(pn), tuple(pt), 1e-6,
                             *k, 0.01, -0.02, -0.1, 1e-6, 5e-4, 4e-4, 1e-6, 1e-6, hist, 0)
        m = dispatch.rolling_contact(model.rolling.id, tuple(pt), *k, 3.0, -1.0, 2.0, 2.2e-4, -f[0] * k[0] -
                                     f[2] * k[2], 1e-6, hist, 0, model.history - 3)
        return np.array([*f, *m]), hist

    (a, ha), (b, hb) = once(pn, pt), once(pn_nan, pt_nan)
    assert np.isfinite(a).all() and np.isfinite(ha).all()
    np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(ha, hb)
