// The data of a `strata report` page: a run folder or a sweep folder read into one JSON object,
// the blob that report.js renders (report_page.h puts it in the page).
//
// Inputs (written by other commands; read by column and key name, extra ones ignored)
// - A run folder (`strata run ... --out DIR --metrics DIR/metrics.json`): metrics.json (pipeline,
//   file, overrides, strata_version, exit_code, partial, error, wall_seconds, peak_rss_mb,
//   metrics, counters, busy_seconds) and the run's output files: PNG map renders, map_server maps
//   (YAML + PGM, strata/formats/map_server.h), TUM trajectories (*.tum, strata/formats/tum.h).
// - A sweep folder (`strata sweep SWEEP.yaml --out DIR`): DIR/sweep.db, SQLite, with the tables
//   sweep (one row: name, file, base, axes, datasets), runs (one row a run: key, point, variants,
//   dataset, seed, overrides, strata_version, exit_code, error, wall_seconds, peak_rss_mb,
//   run_dir, finished, metrics) and values_ (key, name, kind, value: the long form, from which
//   the counters and busy times are taken), and each run's folder at DIR/<run_dir>.
//
// The model (every key always present)
//   kind          "run" | "sweep"
//   title, file   the sweep's name and file, or the run's pipeline and pipeline file
//   overrides     the run's overrides ([] for a sweep: each run has its own)
//   versions      the distinct strata versions of the runs
//   axes          [{name, variants}] in the sweep file's order ([] for a run)
//   datasets      dataset names, in the sweep's order then as first met
//   metrics, counters, busy   the names found in any run, sorted
//   runs          [{key, point, variants, dataset, seed, overrides, strata_version, exit_code,
//                   partial, error, wall_seconds, peak_rss_mb, run_dir, finished, metrics,
//                   counters, busy, pictured}] sorted by the axes' variant order, dataset, seed;
//                   a missing figure is null (exit_code too), metrics/counters/busy hold only
//                   finite numbers
//   pictures      [{run, file, uri}]: each PNG of a pictured run (run: index into runs, file:
//                   relative to the run folder, uri: a base64 data URI)
//   overlays      [{run, map, trajectories: [{file, points: [[x, y], ...]}], picture, uri, width,
//                   height, resolution, origin: [x, y, yaw]}]: for a pictured run with at least
//                   one TUM trajectory, each map_server map. Its image is the PNG render beside
//                   the YAML (NAME.png for NAME.yaml) when that has the grid's size: `picture`
//                   is then its index into pictures (uri null); else `uri` holds the grid's
//                   classes as a grey PNG (occupied 0, free 254, unknown 205, a scale map's
//                   values between; picture null), rows as map_server's (row 0 the top). The
//                   trajectories are every *.tum of the run that parses and has a pose, at
//                   most 4000 points each (evenly thinned, first and last kept), x and y in
//                   metres in the map's frame
//   picture_rule  a sentence for the page: which runs have pictures and what was left out
//   notes         problems that did not stop the page (a trajectory that did not parse, a
//                   picture over the size limit), one line each
//
// Pictures: a run folder's run is pictured. In a sweep, one run per point and dataset is: the
// first in the order above (the lowest seed) whose folder exists, so a sweep of many seeds stays
// a page of sane size. Every PNG under a pictured run folder (4 levels deep, hidden files
// skipped) is inlined, none over 8 MiB and at most 48 MiB of images per page in all; the rest is
// named in picture_rule.
//
// Errors: DIR missing, or holding neither sweep.db nor metrics.json, a metrics.json or a sweep.db
// that cannot be read or parsed (a JSON column that is not JSON, no runs table) are
// strata::InputError naming the file.
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>

namespace strata::report {

// A sweep folder when DIR/sweep.db exists, else a run folder when DIR/metrics.json does.
nlohmann::json loadReport(const std::filesystem::path& dir);

nlohmann::json loadRunFolder(const std::filesystem::path& dir);
nlohmann::json loadSweepFolder(const std::filesystem::path& dir);

}  // namespace strata::report
