"""The master and the log with standard FMI 3.0 co-simulation FMUs that are not ours (the
C corpus in tests/fmus_c3/, issue 28): every type FMI 3.0 adds that a co-simulation moves
(Float32, Int8..UInt64, Binary, arrays), discrete outputs around a stateful integrator,
FMU state for rollback, and a model that ends the simulation; matched against fmpy's
simulate_fmu (an independent master) to 1e-12 and, where fmpy records nothing (String,
Binary), against the model's own formulas."""
import json
import shutil
import subprocess
import sys
import zipfile

import numpy as np
import pytest
from fmpy import simulate_fmu
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

from orchestrator.mcap_log import read_log
from orchestrator.run import run
from orchestrator.scenario import ScenarioError
from tests.corpus_fmus import compiler
from tests.corpus_fmus3 import build_corpus3
from tests.test_fmi_conformance import scenario

pytestmark = pytest.mark.skipif(not compiler(), reason="the C corpus needs a C compiler")

FLOATS = ["x", "x32", "xw"]
INTEGERS = ["counter", "grid"] + [f"out_{kind}" for kind in
                                  ("int8", "uint8", "int16", "uint16", "int32", "uint32",
                                   "int64", "uint64")]
KEY = (0x0A, 0x0B, 0x0C)                     # Types3's Binary start value


@pytest.fixture(scope="module")
def corpus(tmp_path_factory):
    return build_corpus3(tmp_path_factory.mktemp("corpus3"))


def hht_run(path):
    completed = subprocess.run([sys.executable, "-m", "orchestrator.cli", "run", str(path),
                                "--quiet"], capture_output=True, text=True)
    assert completed.returncode == 0, completed.stderr
    return completed.stdout


def test_every_fmi3_type_through_hht_run_matches_fmpy_simulate_fmu(tmp_path, corpus):
    reference = simulate_fmu(str(corpus["Types3"]), stop_time=2.0, step_size=0.01,
                             output=FLOATS + INTEGERS + ["above"])
    path = scenario(tmp_path, "types3", [f"{{name: c, fmu: {corpus['Types3']}}}"],
                    experiment="stop_time: 2.0, step: 0.01")
    assert "status: finished" in hht_run(path)
    times, series = read_log(tmp_path / "types3.mcap").series("/c/outputs")
    assert len(times) == len(reference)
    assert np.max(np.abs(np.array(times) - reference["time"])) <= 1e-12
    for name in FLOATS:                       # x32: a Float32, logged widened to float64
        ours = np.array(series[name], dtype=float).reshape(reference[name].shape)
        assert np.max(np.abs(ours - reference[name].astype(float))) <= 1e-12, name
    for name in INTEGERS:                     # exact, to UInt64's 2**64 - 1
        ours = [np.array(value).reshape(-1).tolist() for value in series[name]]
        assert ours == [np.array(value).reshape(-1).tolist() for value in reference[name]], name
    assert series["above"] == reference["above"].tolist()
    assert series["counter"][-1] == 5 and series["out_uint64"][-1] == 2 ** 64 - 1001 + 5
    for counter, label, digest in zip(series["counter"], series["label"], series["digest"]):
        assert label == f"n:{counter}"
        assert digest == bytes(k ^ counter for k in KEY) + bytes([counter])


def test_every_fmi3_type_is_connectable_and_logged_with_its_type(tmp_path, corpus):
    """a -> b over every type; the log's ros2msg schema (uint64, uint8[], float64[3],
    int16[4]) decodes with mcap_ros2's own CDR decoder to the values our reader gives."""
    fmu = corpus["Types3"]
    wires = ["a.x -> b.u", "a.x32 -> b.scale", "a.xw -> b.w", "a.above -> b.enabled",
             "a.label -> b.prefix", "a.digest -> b.key"] + \
            [f"a.out_{kind} -> b.in_{kind}" for kind in ("int8", "uint8", "int16", "uint16",
                                                         "int32", "uint32", "int64", "uint64")]
    path = scenario(tmp_path, "chain3", [f"{{name: a, fmu: {fmu}}}",
                                         f"{{name: b, fmu: {fmu}, parameters: {{gain: 1.0}}}}"],
                    wires, experiment="stop_time: 1.0, step: 0.01")
    result = run(path)
    assert result.summary.status == "finished"
    contents = read_log(result.log_path)
    _, a_out = contents.series("/a/outputs")
    _, b_in = contents.series("/b/inputs")
    for wire in wires:
        output, target = (side.split(".")[1] for side in wire.split(" -> "))
        assert b_in[target] == a_out[output], wire
    assert isinstance(b_in["key"][-1], bytes) and b_in["in_uint64"][-1] == 2 ** 64 - 1001 + 2
    channel = next(c for c in contents.channels.values() if c.topic == "/a/outputs")
    types = dict(zip(json.loads(channel.metadata["variables"]),
                     json.loads(channel.metadata["types"])))
    assert (types["xw"], types["grid"], types["digest"], types["x32"]) == \
        ("Float64[3]", "Int16[2,2]", "Binary", "Float32")
    with open(result.log_path, "rb") as stream:
        decoded = [message for _, _, _, message in
                   make_reader(stream, decoder_factories=[DecoderFactory()])
                   .iter_decoded_messages(topics=["/a/outputs"])]
    assert len(decoded) == len(a_out["x"])
    for k, message in enumerate(decoded):
        assert message.x == a_out["x"][k] and list(message.xw) == a_out["xw"][k]
        assert list(message.grid) == a_out["grid"][k]
        assert message.out_uint64 == a_out["out_uint64"][k]
        assert bytes(message.digest) == a_out["digest"][k] and message.label == a_out["label"][k]


def test_fmi3_state_is_saved_and_restored_for_richardson_steps(tmp_path, corpus):
    """Richardson steps twice from a restored state (fmi3Get/SetFMUState): x = 2.5 t (a
    state not restored would have advanced twice), the counter the integers x crossed."""
    path = scenario(tmp_path, "richardson3", [f"{{name: c, fmu: {corpus['Types3']}}}"],
                    experiment="stop_time: 2.0, step: 0.01, algorithm: richardson")
    result = run(path)
    assert result.summary.status == "finished" and result.summary.accepted_steps > 1
    times, series = read_log(result.log_path).series("/c/outputs")
    assert series["x"][-1] == pytest.approx(5.0, rel=1e-12) and times[-1] == pytest.approx(2.0)
    for x, counter, grid in zip(series["x"], series["counter"], series["grid"]):
        assert counter == np.floor(x) and grid == [counter * k for k in (1, 2, 3, 4)]


def test_an_fmi3_model_that_ends_the_simulation_ends_the_run_as_fmpy_does(tmp_path, corpus):
    reference = simulate_fmu(str(corpus["Stopper3"]), stop_time=1.0, step_size=0.03,
                             output=["x"])
    path = scenario(tmp_path, "stop3", [f"{{name: s, fmu: {corpus['Stopper3']}}}"],
                    experiment="stop_time: 1.0, step: 0.03")
    assert "status: terminated (s ended the simulation at t = 0.51 s)" in hht_run(path)
    contents = read_log(tmp_path / "stop3.mcap")
    assert contents.metadata["summary"]["status"] == "terminated"
    times, series = contents.series("/s/outputs")
    assert times[-1] == pytest.approx(reference["time"][-1], abs=1e-12)
    assert series["x"][-1] == pytest.approx(reference["x"][-1], abs=1e-12)
    messages = [m["message"] for _, m in contents.messages["/log"] if m["name"] == "s"]
    assert messages == ["end of simulation at t = 0.51 s"]


def test_an_fmi3_clock_is_refused_in_one_line(tmp_path, corpus):
    clocked = tmp_path / "Clocked.fmu"
    shutil.copy(corpus["Types3"], clocked)
    with zipfile.ZipFile(corpus["Types3"]) as archive:
        text = archive.read("modelDescription.xml").decode()
    text = text.replace("</ModelVariables>", '<Clock name="tick" valueReference="70" '
                        'causality="input" variability="discrete" intervalVariability="triggered"/>'
                        '</ModelVariables>')
    with zipfile.ZipFile(corpus["Types3"]) as source, zipfile.ZipFile(clocked, "w") as target:
        for item in source.namelist():
            target.writestr(item, text if item == "modelDescription.xml" else source.read(item))
    path = scenario(tmp_path, "clocked", [f"{{name: c, fmu: {clocked}}}"],
                    experiment="stop_time: 0.1, step: 0.01")
    with pytest.raises(ScenarioError, match="tick is a clock or clocked variable") as error:
        run(path)
    assert "\n" not in str(error.value).strip().splitlines()[-1]


def test_fmi3_floats_drive_the_error_indicator_and_the_rest_do_not(tmp_path, corpus):
    """Variable steps with rollback (FMU state): x (Float64) and x32 (Float32) are watched;
    the integers, String, Binary and arrays jump at events and are not: connecting them too
    takes the same steps. x = 2.5 t."""
    fmu = corpus["Types3"]
    floats = ["a.x -> b.u", "a.x32 -> b.scale"]
    discrete = ["a.xw -> b.w", "a.out_int64 -> b.in_int64", "a.label -> b.prefix",
                "a.digest -> b.key"]
    summaries = []
    for name, wires in (("floats", floats), ("all", floats + discrete)):
        path = scenario(tmp_path, name, [f"{{name: a, fmu: {fmu}}}", f"{{name: b, fmu: {fmu}}}"],
                        wires, experiment="stop_time: 3.0, step: 0.01, algorithm: variable, "
                        "relative_tolerance: 1e-2, absolute_tolerance: 1e-2, max_step: 0.5")
        result = run(path)
        assert result.summary.status == "finished" and result.summary.above_tolerance_steps == 0
        _, a_outputs = read_log(result.log_path).series("/a/outputs")
        assert a_outputs["x"][-1] == pytest.approx(7.5, rel=1e-12)
        summaries.append((result.summary.accepted_steps, result.summary.rejected_steps))
    assert summaries[0] == summaries[1] and summaries[0][1] > 0
