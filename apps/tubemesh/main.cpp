// SPDX-License-Identifier: GPL-3.0-or-later
// The command line: flags -> options -> library calls; exception type -> exit code.
// Exit codes: 0 success, 1 internal error, 2 bad usage or invalid input, 3 not meshable,
// 4 meshed with defects (the files are written for inspection).
#include <pthread.h>
#include <signal.h>
#include <tbb/global_control.h>

#include <CLI/CLI.hpp>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <optional>
#include <thread>

#include "tubemesh/core/batch_allocation.h"
#include "tubemesh/core/error.h"
#include "tubemesh/io/read_cells.h"
#include "tubemesh/io/write_mesh.h"
#include "tubemesh/pipeline/output_staging.h"
#include "tubemesh/pipeline/pipeline.h"
#include "tubemesh/quality/scaled_jacobian.h"
#include "tubemesh/synth/examples.h"

namespace {

using namespace tubemesh;

/// SIGINT, SIGTERM and SIGHUP go to one thread, which removes the staging folders and exits
/// with 128 + the signal (every other thread, TBB's included, starts with them blocked).
void watch_signals() {
  sigset_t signals;
  sigemptyset(&signals);
  for (int signal : {SIGINT, SIGTERM, SIGHUP}) sigaddset(&signals, signal);
  if (pthread_sigmask(SIG_BLOCK, &signals, nullptr) != 0) return;
  std::thread([signals] {
    int signal = 0;
    if (sigwait(&signals, &signal) != 0) return;
    tubemesh::abandon_staging();
    std::fprintf(stderr, "tubemesh: error: interrupted by SIG%s: no result written\n", sigabbrev_np(signal));
    std::_Exit(128 + signal);
  }).detach();
}

int fail(int code, const std::string& what) {
  std::fprintf(stderr, "tubemesh: error: %s\n", what.c_str());
  return code;
}

struct MeshArgs {
  std::string input;
  std::string output = "tubemesh-out";
  std::string stop_after;
  std::optional<double> max_distance;
  std::string first_layer;
  std::string extend;
  std::string wall_thickness;
  std::optional<int> wall_layers;
  std::string core = "ogrid";
  std::vector<std::string> formats{"vtu", "msh"};
  int threads = 0;
  PipelineOptions options;
};

/// A number that is all of `text`, or nothing.
std::optional<double> whole_number(const std::string& text) {
  std::size_t used = 0;
  double value = 0.0;
  try {
    value = std::stod(text, &used);
  } catch (const std::exception&) {
    return std::nullopt;
  }
  if (used != text.size() || !std::isfinite(value)) return std::nullopt;
  return value;
}

/// "--extend": "L" for every end, "K:L,..." per end, or both ("2,1:10": end 1 10, the others 2).
void parse_extend(const std::string& text, FlowExtensionOptions& extensions) {
  if (text.empty()) return;
  const auto refuse = [&] {
    throw InvalidInputError("usage", "--extend: '" + text +
                                         "' is neither a length in diameters for every end (5) nor a list of "
                                         "K:length for vessel ends K (1:5,3:10)");
  };
  std::size_t begin = 0;
  while (begin <= text.size()) {
    const std::size_t comma = std::min(text.find(',', begin), text.size());
    const std::string item = text.substr(begin, comma - begin);
    const std::size_t colon = item.find(':');
    if (colon == std::string::npos) {
      const std::optional<double> length = whole_number(item);
      if (!length) refuse();
      extensions.length = *length;
    } else {
      const std::optional<double> end = whole_number(item.substr(0, colon));
      const std::optional<double> length = whole_number(item.substr(colon + 1));
      if (!end || !length || *end != std::floor(*end) || std::abs(*end) > 1e6) refuse();
      extensions.per_end.emplace_back(static_cast<int>(*end), *length);
    }
    begin = comma + 1;
  }
}

/// A thickness option's value (`flag` "--first-layer", "--wall-thickness"): in the input's
/// units into `absolute`, or "<fraction>r" of the local radius into `relative`; `examples` shows
/// both forms in the refusal.
void parse_thickness(const std::string& text, const std::string& flag, const std::string& examples, double& absolute,
                     double& relative) {
  if (text.empty()) return;
  const bool by_radius = text.back() == 'r' || text.back() == 'R';
  const std::optional<double> value = whole_number(by_radius ? text.substr(0, text.size() - 1) : text);
  if (!value || !(*value > 0.0) || (by_radius && *value >= 1.0))
    throw InvalidInputError("usage", flag + ": '" + text + "' is neither a positive thickness nor a fraction below 1 " +
                                         "of the local radius (" + examples + ")");
  (by_radius ? relative : absolute) = *value;
}

struct ExampleArgs {
  std::string name;
  std::string output;
  bool list = false;
  synth::ExampleOptions options;
  // Unset: chosen from the seed (synth::with_seeded_features).
  std::optional<int> max_furcation;
  std::optional<int> loops;
  std::optional<int> aneurysms;
};

int run_mesh(const std::filesystem::path& input, const std::filesystem::path& output, PipelineOptions options,
             const std::string& stop_after, Progress& progress) {
  if (!stop_after.empty()) {
    const auto stage = parse_stage(stop_after);
    if (!stage)
      throw InvalidInputError("usage",
                              "--stop-after: unknown stage '" + stop_after +
                                  "' (stages: repair centerline decomposition parameterization quad surface hex)");
    options.stop_after = *stage;
  }
  const PipelineResult result = run_pipeline(input, output, options, progress);
  if (!result.defects.empty()) {
    // Printed even under -q: a mesh with defects must never pass for a result.
    std::string line;
    for (const std::string& defect : result.defects) line += (line.empty() ? "" : "; ") + defect;
    std::fprintf(stderr, "tubemesh: defects: %s (files in %s for inspection)\n", line.c_str(), output.string().c_str());
    return 4;
  }
  progress.note("results in " + output.string());
  return 0;
}

/// Writes the example surface and, beside it, its true centerline as "<stem>.centerline.vtp".
std::filesystem::path write_example(const std::string& name, const std::filesystem::path& output,
                                    const synth::ExampleOptions& options, Progress& progress) {
  progress.stage_started("example " + name);
  const Stopwatch clock;
  const synth::Example example = synth::make_example(name, options);
  const auto centerline = output.parent_path() / (output.stem().string() + ".centerline.vtp");
  write_surface(output, example.surface);
  write_vtp(centerline, example.centerline);
  progress.stage_finished("example " + name, clock.seconds());
  progress.note("wrote " + output.string() + " (" + std::to_string(example.surface.triangles.size()) +
                " triangles) and its true centerline " + centerline.string());
  return output;
}

int run_example(const ExampleArgs& args, Progress& progress) {
  if (args.list) {
    for (const std::string& name : synth::example_names())
      std::printf("%-14s %s\n", name.c_str(), synth::example_description(name).c_str());
    return 0;
  }
  if (args.name.empty()) throw InvalidInputError("usage", "example: a NAME is required (see: tubemesh example --list)");
  if (args.output.empty()) throw InvalidInputError("usage", "example: -o FILE is required (.stl, .obj or .vtp)");
  synth::ExampleOptions options = synth::with_seeded_features(args.options);
  if (args.max_furcation) options.max_furcation = *args.max_furcation;
  if (args.loops) options.loops = *args.loops;
  if (args.aneurysms) options.aneurysms = *args.aneurysms;
  if (args.name == "random")
    progress.note("random tree: seed " + std::to_string(options.seed) + ", " + std::to_string(options.branches) +
                  " branches, at most " + std::to_string(options.max_furcation) + " children per junction, " +
                  std::to_string(options.loops) + " loop(s), " + std::to_string(options.aneurysms) + " aneurysm(s)");
  write_example(args.name, args.output, options, progress);
  return 0;
}

int run_demo(const std::filesystem::path& output, Progress& progress) {
  std::error_code error;
  std::filesystem::create_directories(output, error);
  if (error) throw IoError("write", output.string() + ": cannot create output folder (" + error.message() + ")");
  synth::ExampleOptions options;
  const auto input = write_example("y", output / "demo_input.stl", options, progress);
  return run_mesh(input, output, PipelineOptions{}, "", progress);
}

void print_summary(const char* kind, const QualitySummary& s) {
  std::printf("%s: %zu cells, scaled Jacobian min %.6f median %.6f max %.6f, above 0.5: %.2f %%, inverted: %zu\n", kind,
              s.count, s.min, s.median, s.max, 100.0 * s.fraction_above_half, s.inverted);
}

int run_quality(const std::filesystem::path& file) {
  const CellMesh mesh = read_cell_mesh(file);
  if (mesh.hexes.hexes.empty() && mesh.quads.quads.empty())
    throw InvalidInputError("quality", file.string() + ": no hexahedra or quadrilaterals (" +
                                           std::to_string(mesh.other_cells) + " other cells)");
  if (!mesh.hexes.hexes.empty()) print_summary("hex", summarize(scaled_jacobians(mesh.hexes)));
  if (!mesh.quads.quads.empty()) print_summary("quad", summarize(scaled_jacobians(mesh.quads)));
  if (mesh.other_cells > 0) std::printf("other cells (not rated): %zu\n", mesh.other_cells);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  watch_signals();
  tubemesh::use_batch_allocation();
  CLI::App app{"tubemesh: structured all-quad and all-hex meshes of tubular surfaces (vessel trees, pipes)",
               "tubemesh"};
  app.set_version_flag("--version", std::string("tubemesh ") + TUBEMESH_VERSION);
  app.footer(
      "Exit codes: 0 success; 1 internal error; 2 bad usage, unreadable or invalid input; 3 valid input that "
      "cannot be meshed; 4 meshed with defects (inverted hexes, a wall beyond --max-distance, faces a solver "
      "refuses, a vessel wall that folds, overlaps or misses its thickness): the files are written for inspection, "
      "report.json lists them, one line says so even under -q.");
  app.require_subcommand(1);
  bool quiet = false;
  app.add_flag("-q,--quiet", quiet, "no progress lines on stderr");

  MeshArgs mesh;
  CLI::App* mesh_cmd = app.add_subcommand("mesh", "mesh a triangulated tubular surface");
  mesh_cmd->add_option("INPUT", mesh.input, "surface file: .stl .obj .ply .off .vtp .vtk")->required();
  mesh_cmd->add_option("-o,--output", mesh.output, "output folder")->capture_default_str();
  mesh_cmd->add_option("--stop-after", mesh.stop_after,
                       "last stage to run: repair centerline decomposition parameterization quad surface hex");
  mesh_cmd->add_flag("--largest-component", mesh.options.repair.largest_component,
                     "keep the largest connected component instead of refusing several");
  mesh_cmd
      ->add_option("--merge-tolerance", mesh.options.repair.merge_tolerance,
                   "merge vertices closer than this, relative to the bounding-box diagonal")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 0.01));
  mesh_cmd
      ->add_option("--circumferential", mesh.options.parameterization.circumferential,
                   "fewest quads around any branch; the median branch gets this many")
      ->capture_default_str()
      ->check(CLI::Range(4, 10000));
  mesh_cmd
      ->add_option("--density", mesh.options.parameterization.density,
                   "scales the number of cells along, around and (through --radial's default) across every "
                   "branch (above the minimum)")
      ->capture_default_str()
      ->check(CLI::Range(0.01, 1000.0));
  mesh_cmd
      ->add_option("--core", mesh.core,
                   "the volume's core: ogrid, a block of hexes in every cross-section inside a ring of them "
                   "(where every junction is a bifurcation, a chain of them side by side, a trifurcation whose "
                   "4 branch ends each meet the other three, or a ladder of 5 or more ends: two that meet all others "
                   "and the rest in a path, as a quadfurcation or a pentafurcation makes; "
                   "else fan; and where its volume comes out with an inverted hex, the fan's if that folds "
                   "less), or fan, the paper's prisms around an axis")
      ->capture_default_str()
      ->check(CLI::IsMember({"ogrid", "fan"}));
  mesh_cmd
      ->add_option("--radial", mesh.options.hex.radial,
                   "hex layers of the O-grid's ring, from the wall to the core's block, before subdivision "
                   "(each level doubles them; 0: half as thick as the wall's quads are wide, 2 at 12 around, "
                   "more with --density)")
      ->capture_default_str()
      ->check(CLI::Range(0, 64));
  mesh_cmd
      ->add_option("--tolerance", mesh.options.surface.tolerance,
                   "largest error of the Catmull-Clark interpolation of the quad points, relative to "
                   "the bounding-box diagonal")
      ->capture_default_str()
      ->check(CLI::Range(1e-6, 0.05));
  mesh_cmd
      ->add_option("--surface-levels", mesh.options.surface.levels,
                   "Catmull-Clark refinements of the fitted surface written to surface.vtp")
      ->capture_default_str()
      ->check(CLI::Range(0, 5));
  mesh_cmd
      ->add_option("--fit-rounds", mesh.options.surface.approximation_rounds,
                   "rounds of least-squares fitting of the surface to the input after the interpolation "
                   "(0: interpolate the quad points only, as the paper)")
      ->capture_default_str()
      ->check(CLI::Range(0, 100));
  mesh_cmd
      ->add_option("--max-distance", mesh.max_distance,
                   "the hex wall's largest distance from the input, relative to the bounding-box diagonal: "
                   "farther is a defect (exit 4); the surface adds rows along a branch, and the hex levels "
                   "refine, aiming at 0.8 x this (at least twice --tolerance)")
      ->default_str(std::to_string(HexOptions{}.max_wall_distance))
      ->check(CLI::Range(0.0005, 0.05));
  mesh_cmd
      ->add_option("--refinements", mesh.options.surface.max_refinements,
                   "rounds of row insertion for --max-distance at most")
      ->capture_default_str()
      ->check(CLI::Range(0, 10));
  mesh_cmd
      ->add_option("--densifications", mesh.options.surface.max_densifications,
                   "times the tree may be parameterized again, 1.5 x as densely, where added rows "
                   "leave the fit farther than --max-distance")
      ->capture_default_str()
      ->check(CLI::Range(0, 5));
  mesh_cmd
      ->add_option("--levels", mesh.options.hex.levels,
                   "Catmull-Clark solid subdivision steps of the hex mesh, each 8 x the hexes (0: until the "
                   "wall is within --max-distance of the input and the volume within 1 %, or a step gains "
                   "less than 5 %; at least 2, so that --density refines the volume too; at most 3, kept only "
                   "where it meets the aim)")
      ->capture_default_str()
      ->check(CLI::Range(0, 5));
  mesh_cmd
      ->add_option("--max-hexes", mesh.options.hex.max_hexes,
                   "the most hexes: the automatic levels stop before a level that would make more (the report's "
                   "levels_stopped says so), asked-for levels beyond it are refused")
      ->capture_default_str()
      ->check(CLI::Range(std::size_t{1}, std::size_t{50'000'000}));
  mesh_cmd
      ->add_option("--layers", mesh.options.hex.layers.layers,
                   "graded hex layers against the wall, through the junctions and up to the vessel ends' rims "
                   "(0: none)")
      ->capture_default_str()
      ->check(CLI::Range(0, 100));
  mesh_cmd->add_option("--first-layer", mesh.first_layer,
                       "the first wall layer's thickness: in the input's units (0.02), or x the local vessel "
                       "radius with a trailing r (0.01r); default: the layers and the rest of the wall's hex "
                       "grow by --growth throughout");
  mesh_cmd
      ->add_option("--growth", mesh.options.hex.layers.growth, "each wall layer's thickness over the one outside it")
      ->capture_default_str()
      ->check(CLI::Range(1.0, 3.0));
  mesh_cmd
      ->add_option("--formats", mesh.formats,
                   "the volume mesh's files, comma-separated: vtu (hex.vtu and boundary.vtp), msh (hex.msh, Gmsh "
                   "4.1), foam (openfoam/, a case simpleFoam runs as written), inp (hex.inp, Abaqus / CalculiX), "
                   "exo (hex.exo, Exodus II)")
      ->delimiter(',')
      ->check(CLI::IsMember({"vtu", "msh", "foam", "inp", "exo"}))
      ->capture_default_str();
  mesh_cmd
      ->add_option("--inlet", mesh.options.output.inlet,
                   "the vessel end that is the inlet, K as in report.json's input.ends[K - 1]; 0: the largest "
                   "(the other ends are outlet_1, outlet_2, ... in order)")
      ->capture_default_str()
      ->check(CLI::Range(0, 100000));
  mesh_cmd->add_option("--extend", mesh.extend,
                       "flow extensions: straight tubes on the vessel ends, with the end's cross-section, L of its "
                       "diameters long: L for every end, K:L for vessel end K (as in --inlet), or both (2,1:10); "
                       "shortened where one would run into the vessel");
  mesh_cmd->add_option("--wall-thickness", mesh.wall_thickness,
                       "a vessel-wall mesh outside the lumen, sharing its wall's nodes (wall.vtu, wall.msh, wall.inp, "
                       "wall.exo for the formats asked): its thickness in the input's units (0.1), or x the local "
                       "radius with a trailing r (0.15r)");
  mesh_cmd
      ->add_option("--wall-layers", mesh.wall_layers,
                   "hexes through the vessel wall's thickness (default 3; needs --wall-thickness)")
      ->check(CLI::Range(1, 64));
  mesh_cmd
      ->add_option("--threads", mesh.threads,
                   "threads to use at most; 0: every core (the mesh is the same for any count)")
      ->capture_default_str()
      ->check(CLI::Range(0, 1024));
  mesh_cmd->add_flag("-q,--quiet", quiet, "no progress lines on stderr");

  ExampleArgs example;
  CLI::App* example_cmd = app.add_subcommand("example", "write a built-in synthetic tube and its true centerline");
  example_cmd->add_option("NAME", example.name, "example name (see --list)");
  example_cmd->add_option("-o,--output", example.output, "surface file to write: .stl .obj .vtp");
  example_cmd->add_flag("--list", example.list, "list the examples");
  example_cmd->add_flag("--capped", example.options.capped, "flat caps instead of open ends");
  example_cmd->add_option("--seed", example.options.seed, "random seed (random tree)")->capture_default_str();
  example_cmd->add_option("--branches", example.options.branches, "number of branches (random tree)")
      ->capture_default_str()
      ->check(CLI::Range(1, 200));
  example_cmd->add_option("--tortuosity", example.options.tortuosity, "0 straight .. 1 very tortuous (random tree)")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 1.0));
  example_cmd
      ->add_option("--max-furcation", example.max_furcation,
                   "most children at one junction (random tree; default: 3, 4 or 5 chosen from the seed)")
      ->check(CLI::Range(3, 5));
  example_cmd
      ->add_option("--loops", example.loops,
                   "branches joining two tips, each closing a loop (random tree; default: 0 to 2 chosen from the seed)")
      ->check(CLI::Range(0, 4));
  example_cmd
      ->add_option("--aneurysms", example.aneurysms,
                   "saccular aneurysms at a bifurcation or on a branch side (random tree; default: 0 to 2 chosen "
                   "from the seed); loops + aneurysms at most (branches - 1) / 4")
      ->check(CLI::Range(0, 4));
  example_cmd->add_option("--density", example.options.density, "triangle density factor")
      ->capture_default_str()
      ->check(CLI::Range(0.1, 10.0));
  example_cmd->add_flag("-q,--quiet", quiet, "no progress lines on stderr");

  std::string demo_output = "tubemesh-demo";
  CLI::App* demo_cmd = app.add_subcommand("demo", "write a synthetic Y bifurcation and mesh it");
  demo_cmd->add_option("-o,--output", demo_output, "output folder")->capture_default_str();
  demo_cmd->add_flag("-q,--quiet", quiet, "no progress lines on stderr");

  std::string quality_file;
  CLI::App* quality_cmd = app.add_subcommand("quality", "scaled Jacobian summary of a .vtu, .vtp or .msh mesh");
  quality_cmd->add_option("FILE", quality_file, "mesh file")->required();

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::string what = e.what();
    return fail(2, "usage: " + what + " (see: tubemesh --help)");
  }

  Progress progress(quiet);
  try {
    if (mesh_cmd->parsed()) {
      parse_thickness(mesh.first_layer, "--first-layer", "0.02 or 0.01r", mesh.options.hex.layers.first_layer,
                      mesh.options.hex.layers.first_layer_radius);
      parse_extend(mesh.extend, mesh.options.hex.extensions);
      parse_thickness(mesh.wall_thickness, "--wall-thickness", "0.1 or 0.15r", mesh.options.wall.thickness,
                      mesh.options.wall.thickness_radius);
      const auto asked = [&](const char* format) {
        return std::find(mesh.formats.begin(), mesh.formats.end(), format) != mesh.formats.end();
      };
      mesh.options.output.vtu = asked("vtu");
      mesh.options.output.msh = asked("msh");
      mesh.options.output.foam = asked("foam");
      mesh.options.output.inp = asked("inp");
      mesh.options.output.exo = asked("exo");
      if (!mesh.wall_thickness.empty() && !(asked("vtu") || asked("msh") || asked("inp") || asked("exo")))
        throw InvalidInputError("usage",
                                "--wall-thickness: the vessel wall is written as vtu, msh, inp or exo, and "
                                "--formats asks for none of them");
      if (mesh.wall_layers) {
        if (mesh.wall_thickness.empty()) throw InvalidInputError("usage", "--wall-layers needs --wall-thickness T");
        mesh.options.wall.layers = *mesh.wall_layers;
      }
      mesh.options.parameterization.block_core = mesh.core == "ogrid";
      if (!mesh.first_layer.empty() && mesh.options.hex.layers.layers == 0)
        throw InvalidInputError("usage", "--first-layer needs --layers N");
      if (mesh.max_distance) {
        // The aim leaves room for the subdivided wall, which lies a little off the fitted surface.
        mesh.options.surface.max_distance = mesh.options.hex.max_distance = 0.8 * *mesh.max_distance;
        mesh.options.hex.max_wall_distance = *mesh.max_distance;
      }
      std::optional<tbb::global_control> threads;
      if (mesh.threads > 0) threads.emplace(tbb::global_control::max_allowed_parallelism, mesh.threads);
      return run_mesh(mesh.input, mesh.output, mesh.options, mesh.stop_after, progress);
    }
    if (example_cmd->parsed()) return run_example(example, progress);
    if (demo_cmd->parsed()) return run_demo(demo_output, progress);
    if (quality_cmd->parsed()) return run_quality(quality_file);
  } catch (...) {
    const Failure failure = current_failure();
    return fail(failure.exit_code, failure.message);
  }
  return fail(2, "usage: no command (see: tubemesh --help)");
}
