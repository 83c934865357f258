"""The vocabularies (cgopt.ToeExtension, cgopt.SolverMethod, ...): made from the C++ name tables,
taken wherever a name is, and the renamed solver method's old name accepted with a warning."""

import subprocess
import warnings

import pytest

import cgopt
from conftest import cg_solve_path


def test_every_vocabulary_is_a_str_enum_of_the_cpp_names():
    for name, names in cgopt._core.VOCABULARIES.items():
        vocab = getattr(cgopt, name)
        assert issubclass(vocab, cgopt.Vocabulary) and issubclass(vocab, str)
        assert vocab.names() == names and len(names) == len(set(names)) > 0
        for member in vocab:
            assert member == member.value and str(member) == member.value and f"{member}" == member.value


def test_the_terrain_types_are_the_presets_csv_the_families_and_stochastic():
    assert cgopt.TerrainType.names() == ["preset", "csv", *cgopt.TERRAIN_FAMILIES, "stochastic"]
    assert cgopt.TerrainFamily.names() == list(cgopt.TERRAIN_FAMILIES)


def test_each_name_the_config_reader_accepts_is_a_member():
    # The INI reader and Python take exactly the vocabulary's names: every member parses and is
    # written back as itself; a name outside it is refused with the list of names.
    sections = {
        cgopt.ToeExtension: ("model", "toe_extension"),
        cgopt.ToeOffModel: ("model", "toe_off"),
        cgopt.SolverMethod: ("solver", "method"),
        cgopt.ControllerKind: ("trial", "controller"),
        cgopt.TerrainType: ("terrain", "type"),
    }
    for vocab, (section, key) in sections.items():
        for member in vocab:
            extra = "csv = profile.csv\n" if member == cgopt.TerrainType.csv else ""
            try:
                text = cgopt.Config.parse(f"[{section}]\n{key} = {member}\n{extra}").to_ini()
            except cgopt.ConfigError as e:  # a name accepted, then refused for what else it needs
                assert "not_a_name" not in str(e) and "allowed" not in str(e), e
                continue
            assert f"\n{key} = {member.value} " in text or f"\n{key} = {member.value}\n" in text
        with pytest.raises(cgopt.ConfigError, match=vocab.names()[0]):
            cgopt.Config.parse(f"[{section}]\n{key} = not_a_name\n")


def test_members_go_where_names_go_and_read_back_equal():
    m = cgopt.ModelParams(toe_extension=cgopt.ToeExtension.at_vertical, toe_off=cgopt.ToeOffModel.unchecked)
    assert m.toe_extension == cgopt.ToeExtension.at_vertical and m.toe_off == "unchecked"
    s = cgopt.SolverParams(method=cgopt.SolverMethod.gauss_seidel)
    assert s.method == cgopt.SolverMethod.gauss_seidel


def test_the_old_solver_method_name_mpi_is_modified_pi_with_a_deprecation_warning():
    assert cgopt.SolverMethod.aliases() == {"mpi": "modified_pi"}
    assert "mpi" not in cgopt.SolverMethod.names()
    with pytest.warns(DeprecationWarning, match="'mpi' is deprecated: use 'modified_pi'"):
        s = cgopt.SolverParams(method="mpi")
    assert s.method == cgopt.SolverMethod.modified_pi
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert cgopt.SolverParams(method="modified_pi").method == "modified_pi"
    c = cgopt.Config.parse("[solver]\ngamma = 0.9\nmethod = mpi\n", "job.ini")
    assert c.warnings == ["job.ini:3: [solver] method: 'mpi' is deprecated: use 'modified_pi'"]
    assert "\nmethod = modified_pi" in c.to_ini()
    assert cgopt.Config.parse("[solver]\nmethod = modified_pi\n").warnings == []


def test_cg_solve_prints_the_deprecation_and_resolves_the_new_name(tmp_path):
    cfg = tmp_path / "job.ini"
    cfg.write_text("[solver]\nmethod = mpi\n")
    r = subprocess.run([cg_solve_path(), str(cfg), "--resolved"], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert f"cg_solve: warning: {cfg}:2: [solver] method: 'mpi' is deprecated: use 'modified_pi'" in r.stderr
    assert "\nmethod = modified_pi" in r.stdout
