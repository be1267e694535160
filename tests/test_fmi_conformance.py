"""The master and the log with standard FMI 2.0 FMUs that are not ours (the C corpus in
tests/fmus_c/): every variable type, event-driven discrete outputs, a model that ends the
simulation, discards, an FMU without state or variable steps (issue 17)."""
import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
from fmpy import simulate_fmu
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

from orchestrator.algorithms import StepControl
from orchestrator.mcap_log import read_log
from orchestrator.run import run
from orchestrator.scenario import ScenarioError
from tests.corpus_fmus import build_corpus
from tests.master_fixtures import write_scenario

pytestmark = pytest.mark.skipif(not __import__("tests.corpus_fmus", fromlist=["x"]).compiler(),
                                reason="the C corpus needs a C compiler")


@pytest.fixture(scope="module")
def corpus(tmp_path_factory):
    return build_corpus(tmp_path_factory.mktemp("corpus"))


def scenario(folder, name, components, connections=(), experiment="", logging=""):
    lines = "\n".join(f"  - {c}" for c in components)
    wires = json.dumps(list(connections))
    return write_scenario(folder, name, f"""
components:
{lines}
connections: {wires}
experiment: {{{experiment}}}
logging: {{output: {folder / (name + '.mcap')}{logging}}}
""")


def test_every_type_runs_and_matches_fmpy_simulate_fmu(tmp_path, corpus):
    outputs = ["x", "level", "counter", "above", "phase"]
    reference = simulate_fmu(str(corpus["TypesCounter"]), stop_time=2.0, step_size=0.01,
                             output=outputs)
    path = scenario(tmp_path, "types", [f"{{name: c, fmu: {corpus['TypesCounter']}}}"],
                    experiment="stop_time: 2.0, step: 0.01")
    result = run(path)
    assert result.summary.status == "finished"
    times, series = read_log(result.log_path).series("/c/outputs")
    assert np.max(np.abs(np.array(times) - reference["time"])) <= 1e-12
    for name in outputs:
        ours = np.array(series[name], dtype=float)
        assert np.max(np.abs(ours - reference[name].astype(float))) <= 1e-12, name
    assert series["counter"][-1] == 4 and isinstance(series["counter"][-1], int)
    assert series["above"][-1] is True and series["phase"][-1] == 1
    assert series["label"][-1] == "n:4:corpus"          # String output, logged as a string


def test_the_typed_reader_returns_values_in_the_order_asked_for(corpus):
    from orchestrator.instance import FmuInstance
    instance = FmuInstance(corpus["TypesCounter"], "c")
    try:
        instance.initialize({})
        assert instance.reader(["phase"])() == [1]                    # one Enumeration
        assert instance.reader(["above"])() == [False]                # one Boolean
        values = instance.reader(["phase", "x", "above", "counter", "level", "label"])()
        assert values == [1, 0.0, False, 0, 0.0, "n:0:corpus"]
        assert instance.reader(["counter", "above", "x"])() == [0, False, 0.0]
    finally:
        instance.close()


def test_every_type_is_connectable_and_logged_with_its_type(tmp_path, corpus):
    """a -> b over all five types; the log's ros2msg schema decodes with mcap_ros2's own
    CDR decoder (an independent reader) to the values our reader gives."""
    fmu = corpus["TypesCounter"]
    path = scenario(tmp_path, "chain", [f"{{name: a, fmu: {fmu}}}",
                                        f"{{name: b, fmu: {fmu}, parameters: {{tag: second}}}}"],
                    ["a.x -> b.u", "a.counter -> b.increment", "a.above -> b.enabled",
                     "a.phase -> b.mode", "a.label -> b.prefix"],
                    experiment="stop_time: 1.0, step: 0.01")
    result = run(path)
    assert result.summary.status == "finished"
    contents = read_log(result.log_path)
    _, inputs = contents.series("/b/inputs")
    _, a_outputs = contents.series("/a/outputs")
    assert inputs["prefix"][-1] == a_outputs["label"][-1] == "n:2:corpus"
    assert inputs["increment"] == a_outputs["counter"]
    assert inputs["enabled"] == a_outputs["above"] and isinstance(inputs["enabled"][0], bool)
    _, b_outputs = contents.series("/b/outputs")
    assert b_outputs["label"][-1].startswith("n:2:corpus:")
    channel = next(c for c in contents.channels.values() if c.topic == "/b/outputs")
    assert json.loads(channel.metadata["types"]) == ["Real", "Real", "Integer", "Boolean",
                                                     "Enumeration", "String"]
    with open(result.log_path, "rb") as stream:
        decoded = [(message.log_time, ros_message) for _, _, message, ros_message in
                   make_reader(stream, decoder_factories=[DecoderFactory()])
                   .iter_decoded_messages(topics=["/b/outputs"])]
    assert len(decoded) == len(b_outputs["x"])
    for k, (_, message) in enumerate(decoded):
        assert message.x == b_outputs["x"][k] and message.label == b_outputs["label"][k]
        assert message.counter == b_outputs["counter"][k]
        assert message.above == b_outputs["above"][k] and message.phase == b_outputs["phase"][k]


def test_discrete_outputs_do_not_drive_the_error_indicator(tmp_path, corpus):
    """x grows linearly (its zero-order-hold error is set by the tolerance); level,
    counter, above, phase and label jump at events. Only x may shrink the steps."""
    fmu = corpus["TypesCounter"]
    path = scenario(tmp_path, "variable", [f"{{name: a, fmu: {fmu}}}", f"{{name: b, fmu: {fmu}}}"],
                    ["a.x -> b.u", "a.counter -> b.increment", "a.above -> b.enabled",
                     "a.phase -> b.mode", "a.label -> b.prefix"],
                    experiment="stop_time: 3.0, step: 0.01, algorithm: variable, "
                               "relative_tolerance: 1e-2, absolute_tolerance: 1e-2, max_step: 0.5")
    result = run(path)
    assert result.summary.status == "finished"
    assert result.summary.above_tolerance_steps == 0
    assert result.summary.accepted_steps + result.summary.rejected_steps < 300
    _, a_outputs = read_log(result.log_path).series("/a/outputs")
    assert a_outputs["x"][-1] == pytest.approx(6.3, rel=1e-12)    # x' = 2.1 u, u = 1


def test_a_model_that_ends_the_simulation_ends_the_run_cleanly(tmp_path, corpus):
    reference = simulate_fmu(str(corpus["Stopper"]), stop_time=1.0, step_size=0.03, output=["x"])
    for algorithm in ("fixed", "variable"):
        path = scenario(tmp_path, f"stop_{algorithm}", [f"{{name: s, fmu: {corpus['Stopper']}}}"],
                        experiment=f"stop_time: 1.0, step: 0.03, algorithm: {algorithm}, "
                                   "max_step: 0.03")
        completed = subprocess.run([sys.executable, "-m", "orchestrator.cli", "run", str(path),
                                    "--quiet"], capture_output=True, text=True)
        assert completed.returncode == 0, completed.stderr
        assert "status: terminated (s ended the simulation at t = 0.5 s)" in completed.stdout
        contents = read_log(tmp_path / f"stop_{algorithm}.mcap")
        assert not contents.truncated and contents.metadata["summary"]["status"] == "terminated"
        times, series = contents.series("/s/outputs")
        assert times[-1] == pytest.approx(0.5, abs=1e-12) and series["x"][-1] == pytest.approx(0.5)
        assert times[-1] == pytest.approx(reference["time"][-1], abs=1e-12)
        assert series["x"][-1] == pytest.approx(reference["x"][-1], abs=1e-12)


def test_capabilities_are_checked_before_the_algorithm_is_chosen(tmp_path, corpus):
    fixed_only = corpus["FixedStepOnly"]
    for experiment, message in (("algorithm: variable, rollback: false",
                                 "fixed communication steps only"),
                                ("algorithm: variable", "cannot save its state"),
                                ("algorithm: richardson", "cannot save its state")):
        path = scenario(tmp_path, "capable", [f"{{name: f, fmu: {fixed_only}}}"],
                        experiment=f"stop_time: 1.0, step: 0.03, {experiment}")
        with pytest.raises(ScenarioError, match=message):
            run(path)
    path = scenario(tmp_path, "fixed", [f"{{name: f, fmu: {fixed_only}}}"],
                    experiment="stop_time: 1.0, step: 0.03")
    result = run(path)            # 33 steps of 30 ms and a last one of 10 ms: accepted
    assert result.summary.status == "finished"
    _, series = read_log(result.log_path).series("/f/outputs")
    assert series["steps"][-1] == 34 and series["x"][-1] == pytest.approx(1.0)


@pytest.mark.parametrize("budget", [0, 2])
def test_an_exhausted_rejection_budget_fails_the_run_with_the_log_closed(tmp_path, corpus, budget):
    path = scenario(tmp_path, f"budget{budget}",
                    [f"{{name: picky, fmu: {corpus['StepLimited']}, parameters: {{max_step: 1e-4}}}}"],
                    experiment=f"stop_time: 0.1, step: 0.01, algorithm: variable, "
                               f"max_rejections: {budget}, min_step: 1e-6")
    result = run(path)
    assert result.summary.status == "failed"
    assert f"max_rejections ({budget}) exhausted" in result.summary.message
    assert result.summary.rejected_steps == budget
    contents = read_log(result.log_path)
    assert not contents.truncated and contents.metadata["summary"]["status"] == "failed"


def test_steps_above_tolerance_at_min_step_are_warned_counted_and_collapse_fails(tmp_path, corpus):
    fmu = corpus["TypesCounter"]
    common = ("stop_time: 0.2, step: 0.01, min_step: 0.01, algorithm: variable, "
              "relative_tolerance: 1e-9, absolute_tolerance: 1e-9")
    path = scenario(tmp_path, "above", [f"{{name: a, fmu: {fmu}}}", f"{{name: b, fmu: {fmu}}}"],
                    ["a.x -> b.u"], experiment=common)
    result = run(path)
    assert result.summary.status == "finished" and result.summary.above_tolerance_steps == 20
    contents = read_log(result.log_path)
    warnings = [m for _, m in contents.messages["/log"] if m["name"] == "master"
                and m["level"] >= 3]                   # foxglove.Log WARNING and above
    assert len(warnings) == 1 and "accepted with error indicator" in warnings[0]["message"]
    assert contents.metadata["summary"]["above_tolerance_steps"] == "20"
    path = scenario(tmp_path, "collapse", [f"{{name: a, fmu: {fmu}}}", f"{{name: b, fmu: {fmu}}}"],
                    ["a.x -> b.u"], experiment=common + ", max_steps_at_min_step: 5")
    result = run(path)
    assert result.summary.status == "failed" and "steps collapsed" in result.summary.message


def test_richardson_proposes_with_the_previous_error(tmp_path, corpus, monkeypatch):
    """The PI controller's proportional term uses the error of the step before."""
    seen = []
    original = StepControl.propose

    def spy(self, h, error, previous_error):
        seen.append((error, previous_error))
        return original(self, h, error, previous_error)
    monkeypatch.setattr(StepControl, "propose", spy)
    fmu = corpus["TypesCounter"]
    path = scenario(tmp_path, "richardson", [f"{{name: a, fmu: {fmu}}}", f"{{name: b, fmu: {fmu}}}"],
                    ["a.x -> b.u"], experiment="stop_time: 0.5, step: 0.01, algorithm: richardson")
    assert run(path).summary.status == "finished"
    assert len(seen) > 3 and any(error != previous for error, previous in seen[1:])


def test_messages_are_attributed_to_the_instance_that_wrote_them(tmp_path, corpus):
    """Stopper (first) logs at its end; TypesCounter (instantiated after it) does not."""
    path = scenario(tmp_path, "messages", [f"{{name: first, fmu: {corpus['Stopper']}}}",
                                           f"{{name: second, fmu: {corpus['TypesCounter']}}}"],
                    experiment="stop_time: 1.0, step: 0.1")
    contents = read_log(run(path).log_path)
    fmu_messages = [m for _, m in contents.messages["/log"] if m["name"] != "master"]
    assert [(m["name"], m["message"]) for m in fmu_messages] == \
        [("first", "end of simulation at t = 0.5 s")]


def temporary_folders(folder):
    return sorted(p.name for p in folder.iterdir())


def test_no_extraction_folder_is_left_behind(tmp_path, corpus):
    scratch = tmp_path / "tmp"
    scratch.mkdir()
    path = scenario(tmp_path, "clean", [f"{{name: s, fmu: {corpus['Stopper']}}}",
                                        f"{{name: f, fmu: {corpus['FixedStepOnly']}}}"],
                    experiment="stop_time: 1.0, step: 0.1")
    completed = subprocess.run([sys.executable, "-m", "orchestrator.cli", "run", str(path),
                                "--quiet"], capture_output=True, text=True,
                               env={**os.environ, "TMPDIR": str(scratch)})
    assert completed.returncode == 0, completed.stderr
    assert temporary_folders(scratch) == []


@pytest.mark.parametrize("number", [signal.SIGINT, signal.SIGTERM])
def test_a_signal_stops_the_run_with_the_log_closed(tmp_path, corpus, number):
    fmu = corpus["TypesCounter"]
    path = scenario(tmp_path, "long", [f"{{name: a, fmu: {fmu}}}", f"{{name: b, fmu: {fmu}}}"],
                    ["a.x -> b.u", "a.label -> b.prefix"],
                    experiment="stop_time: 1000.0, step: 0.0001")
    process = subprocess.Popen([sys.executable, "-m", "orchestrator.cli", "run", str(path),
                                "--quiet"], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                               text=True)
    log = tmp_path / "long.mcap"
    deadline = time.monotonic() + 60
    while (not log.exists() or log.stat().st_size < 300_000) and time.monotonic() < deadline:
        time.sleep(0.1)
    process.send_signal(number)
    out, err = process.communicate(timeout=60)
    assert process.returncode == 128 + number, err
    assert "Traceback" not in out + err
    assert f"status: interrupted (interrupted by {signal.Signals(number).name} at t = " in out
    contents = read_log(log)
    assert not contents.truncated
    assert contents.metadata["summary"]["status"] == "interrupted"
    times, _ = contents.series("/a/outputs")
    assert float(contents.metadata["summary"]["end_time"]) == pytest.approx(times[-1])
