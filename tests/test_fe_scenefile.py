"""Scene files: tables and keys checked with a did-you-mean, values kept as written."""

import json

import pytest

from kiricalc.fe.scenefile import SCENE_KEYS, read_scene_file


def _write(tmp_path, text, name="scene.toml"):
    path = tmp_path / name
    path.write_text(text)
    return path


def test_a_scene_file_reads_its_tables_as_written(tmp_path):
    path = _write(tmp_path, '[design]\nL = "40mm"\nlam = [1.4, "1.6"]\nthinning = false\n'
                            '[pattern]\nname = "full"\n[mesh]\nsubstrate_layers = 2\n'
                            '[effects]\ncontact = false\n[outputs]\nvtu = "x.vtu"\n')  # fmt: skip
    doc = read_scene_file(path)
    assert doc["design"] == {"L": "40mm", "lam": ["1.4", "1.6"], "thinning": False}
    assert doc["pattern"] == {"name": "full"} and doc["mesh"] == {"substrate_layers": 2}
    assert doc["effects"] == {"contact": False} and doc["outputs"] == {"vtu": "x.vtu"}


@pytest.mark.parametrize("text, message", [
    ("[desing]\nL = 1\n", "unknown table [desing] (did you mean 'design'?)"),
    ("[design]\nlamda = 1.4\n", "unknown key 'lamda' in [design] (did you mean 'lam'?)"),
    ("[design]\nthinning = 'yes'\n", "[design] thinning must be true or false"),
    ("[mesh]\nsubstrate_layers = 0\n", "[mesh] substrate_layers must be a whole number >= 1"),
    ("[design]\nlam = 1.4\nlam_range = '1:2:0.5'\n", "takes lam or lam_range, not both"),
    ("[design\n", "is not valid TOML"),
])  # fmt: skip
def test_a_bad_scene_file_names_the_file_the_table_and_the_key(tmp_path, text, message):
    with pytest.raises(ValueError) as err:
        read_scene_file(_write(tmp_path, text))
    assert message in str(err.value) and "scene.toml" in str(err.value)


def test_a_result_s_json_is_a_scene_file(tmp_path):
    path = _write(tmp_path, json.dumps({"command": "verify", "scene": {"design": {"L": "40mm"}}}),
                  "result.json")  # fmt: skip
    assert read_scene_file(path) == {"design": {"L": "40mm"}}
    assert set(SCENE_KEYS) == {"design", "pattern", "mesh", "effects", "solver", "outputs"}
