"""Figures and the report of ``selfright reproduce``.

:mod:`selfright.report.figures` has one function per figure, each taking result objects, with
:mod:`selfright.report.study_maps` (the study's maps beside the model's),
:mod:`selfright.report.design_figure` (design maps), :mod:`selfright.report.landscape_scan_figure`
(barriers over joint angles), :mod:`selfright.report.leg_robot_figures` (the leg-assisted
robot, docs/leg-robot.md), :mod:`selfright.report.search_figure` (the convergence of a
calibration's search), :mod:`selfright.report.terrain_figure` (P_right on a slope,
docs/terrain.md) and :mod:`selfright.report.diagrams` (the documentation's drawings).
:mod:`selfright.report.document` is the report itself (sections, the headline table, Markdown
and HTML, the staged report folder). One module per section formats the results of its
models without computing anything: :mod:`selfright.report.planar_section`,
:mod:`selfright.report.falling_section`, :mod:`selfright.report.landscape_section`,
:mod:`selfright.report.simulation_section`, :mod:`selfright.report.sweep_section` (the
sweeps and the calibration check), :mod:`selfright.report.asymmetric_path_section` (the path
of small asymmetric trials), :mod:`selfright.report.leg_robot_section` (the leg-assisted
robot) and :mod:`selfright.report.terrain_section` (slopes, compliant and rough ground).
:mod:`selfright.report.reproduce` runs the steps: it computes each section's results through
the library and hands them to its builder; :mod:`selfright.report.step_pool` shares the steps
between processes and times them.
:mod:`selfright.report.folder_summary` writes the summary of a sweep or design folder
(``selfright plot``), and :mod:`selfright.report.explorer` the offline landscape explorer.
"""
