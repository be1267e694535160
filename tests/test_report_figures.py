"""The report a paper reader gets: the paper's §3 values drawn on Figs. 4, 5 and 7, Fig. 6
on the grid the log says (spacing from the contact's parameters) with no overlapping tick
labels, and report.md tables that keep their columns."""
import re

import matplotlib.pyplot as plt
import pytest

from shoulder.report import (PAPER_POINTS, Run, agreement, force_figure, hht_figure,
                                 markdown, metrics, pressure_figure, strain_figure)
from orchestrator.run import run

SCENARIO = "scenarios/abduction_6dof.yaml"
# 60 deg in 1 s after the 0.5-s rest (reaches 30 deg for Fig. 6), on a 3-mm pressure grid
# (the contact's default is 4 mm): ~3 s here.
FAST = ["parameters.final_elevation_deg=60", "parameters.motion_duration=1.0",
        "experiment.stop_time=1.6", "contact.pressure_grid_spacing=0.003"]


@pytest.fixture(scope="module")
def fast_run(tmp_path_factory, built_fmus):
    result = run(SCENARIO, FAST, tmp_path_factory.mktemp("report") / "fast.mcap")
    assert result.summary.status == "finished"
    return Run(result.log_path)


def labelled(figure):
    """{legend label: artist} over every axis of a figure."""
    return {artist.get_label(): artist for axis in figure.axes
            for artist in [*axis.lines, *axis.collections, *axis.patches, *axis.containers]
            if not artist.get_label().startswith("_")}


def test_fig5_and_fig7_draw_the_papers_points_with_their_section(fast_run):
    for figure, key in ((force_figure(fast_run, None), "fig5"), (strain_figure(fast_run), "fig7")):
        artists = {label: a for label, a in labelled(figure).items() if "§3" in label}
        (points,) = artists.values()
        assert list(zip(*points.get_data())) == [(a, v) for a, v, _ in PAPER_POINTS[key]]
        assert figure.axes[0].get_xlim() == (0.0, 155.0)   # the paper's 150 deg, always
        plt.close(figure)
    assert PAPER_POINTS["fig5"] == [(90.0, 660.0, "§3: 660 N (87 % BW) at 90 deg")]


def test_fig4_marks_what_section_3_says(fast_run):
    figure = hht_figure(fast_run)
    labels = labelled(figure)
    for text in ("§3: most superior at 90 deg", "§3: posterior (< 0) throughout",
                 "§3: translates anteriorly 60-100 deg", "§3: medial HHT < 1.2 mm",
                 "§3: IS range around 2.5 mm (from our maximum)",
                 "§3: PA range < 0.5 mm (from our maximum)"):
        assert text in labels, text
    assert labels["§3: medial HHT < 1.2 mm"].get_ydata()[0] == -1.2
    bar = labels["§3: IS range around 2.5 mm (from our maximum)"].lines[2][0]   # the bar
    (top, bottom), = [sorted(segment[:, 1], reverse=True) for segment in bar.get_segments()]
    assert top - bottom == pytest.approx(2.5)
    assert top == pytest.approx(1e3 * fast_run.arm("hht_superior").max())
    plt.close(figure)


def overlaps(boxes):
    return [(a, b) for i, (a, box) in enumerate(boxes) for b, other in boxes[i + 1:]
            if box.overlaps(other)]


def test_fig6_reads_the_grid_spacing_from_the_log_and_its_labels_do_not_overlap(fast_run):
    """9 nodes 3 mm apart: the maps span +-12 mm (with the old hard-coded 4 mm: +-18)."""
    assert fast_run.contact_parameters["pressure_grid_spacing"] == 0.003
    figure = pressure_figure(fast_run)
    drawn = [axis for axis in figure.axes if axis.get_title().startswith("30 deg")]
    (axis,) = drawn
    assert axis.get_xlim() == axis.get_ylim() == (-12.0, 12.0)
    assert "9 x 9 nodes 3 mm apart" in figure._suptitle.get_text()
    assert "(paper 0.50)" in axis.get_title()
    figure.canvas.draw()
    renderer = figure.canvas.get_renderer()
    boxes = [(label.get_text(), label.get_window_extent(renderer))
             for axis in figure.axes if axis.axison for label in
             [*axis.get_xticklabels(), *axis.get_yticklabels(), axis.xaxis.label,
              axis.yaxis.label, axis.title]
             if label.get_visible() and label.get_text()]
    assert len(boxes) > 10 and not overlaps(boxes)
    plt.close(figure)


def cells(line):
    """A GitHub-flavoured markdown table row split on its unescaped pipes."""
    return [c.strip() for c in re.split(r"(?<!\\)\|", line.strip())[1:-1]]


def test_report_table_keeps_its_columns_and_says_by_how_much_a_value_misses(fast_run):
    assert agreement("is_range_mm", 3.45) == "no (off by 38 %; tolerance 25 %)"
    assert agreement("is_range_mm", 2.6) == "yes (off by 4 %; tolerance 25 %)"
    assert agreement("force_3dof_difference", 0.09) == "no (50 % above the paper's bound)"
    values = metrics(fast_run, None)
    values["complete_motion"] = True            # scored, as for a complete run
    values["force_3dof_difference"] = 0.03
    table = [line for line in markdown(values, fast_run.path, None).splitlines()
             if line.startswith("|")]
    assert len(table) == 15 and all(len(cells(line)) == 4 for line in table)
    (force,) = [line for line in table if line.startswith("| max \\|F_3DOF")]
    assert cells(force)[3] == "yes (<= the paper's bound)"
    assert not any("within" in line for line in table)
