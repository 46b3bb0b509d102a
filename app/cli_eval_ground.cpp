#include "app/cli_eval_ground.hpp"

#include <cstdio>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "app/cli_output.hpp"
#include "app/cli_enum_options.hpp"
#include "core/eval/ground_eval.hpp"
#include "sim/drives.hpp"

namespace terrascope::cli {

void add_eval_ground_command(CLI::App& app, EvalGroundArgs& args) {
  CLI::App* cmd = app.add_subcommand("eval-ground", "Score ground segmentation against the simulator's labels");
  cmd->add_option("--seconds", args.seconds, "Length of each drive in seconds")->check(CLI::PositiveNumber);
  cmd->add_option("--drive", args.drive, "default, hilly or all")->check(CLI::IsMember({"default", "hilly", "all"}));
  cmd->add_option("--seed", args.seed, "World and navigation seed (1: the tuning seed)");
  add_attitude_smoothing_option(*cmd, args.attitude_smoothing);
  cmd->add_option("--json", args.json_path, "Also write the scores as JSON");
  cmd->add_flag("-v,--verbose", args.verbose, "Also print the errors by SemanticKITTI class");
}

int run_eval_ground(const EvalGroundArgs& args) {
  const std::vector<std::string> drives =
      args.drive == "all" ? std::vector<std::string>{"default", "hilly"} : std::vector<std::string>{args.drive};
  std::vector<GroundSegmentationConfig> methods(2);
  methods[0].method = GroundMethod::kGlobalHistogram;
  methods[1].method = GroundMethod::kLocalHistogram;
  const char* names[] = {"paper (global histogram)", "local histogram"};
  const GroundSegmentationConfig defaults;
  const bool verbose = args.verbose;

  nlohmann::json json = nlohmann::json::array();
  std::printf("%-8s %-5s %-26s %9s %9s %9s %12s %10s\n", "drive", "seed", "method", "precision", "recall", "F1",
              "voxels", "median ms");
  for (const std::string& drive : drives) {
    sim::SimConfig config = *sim::standard_drive(drive, args.seed, args.seconds);
    config.render_cameras = false;
    sim::SimSource source(config);
    auto labels = [&source](std::size_t) { return std::optional(source.truth().labels); };
    RegistrationConfig registration;
    registration.trajectory.attitude_smoothing = args.attitude_smoothing;
    const std::vector<GroundScores> scores = evaluate_ground(source, labels, registration, methods);
    for (std::size_t m = 0; m < methods.size(); ++m) {
      const GroundScores& s = scores[m];
      const std::size_t voxels = s.true_ground + s.false_ground + s.missed_ground + s.true_nonground;
      const bool is_default = methods[m].method == defaults.method;
      std::printf("%-8s %-5llu %-26s %9.2f %9.2f %9.2f %12zu %10.3f%s\n", drive.c_str(),
                  static_cast<unsigned long long>(args.seed), names[m], s.precision(), s.recall(), s.f1(), voxels,
                  s.segmentation_ms_median, is_default ? "  (default)" : "");
      std::string errors = "          false ground by class:";
      for (const auto& [label, n] : s.false_ground_by_label)
        errors += " " + std::to_string(label) + ":" + std::to_string(n);
      errors += "; missed ground by class:";
      for (const auto& [label, n] : s.missed_ground_by_label)
        errors += " " + std::to_string(label) + ":" + std::to_string(n);
      if (verbose) std::printf("%s\n", errors.c_str());
      json.push_back({{"drive", drive},
                      {"seed", args.seed},
                      {"seconds", args.seconds},
                      {"method", m == 0 ? "global" : "local"},
                      {"default", is_default},
                      {"precision", s.precision()},
                      {"recall", s.recall()},
                      {"f1", s.f1()},
                      {"true_ground", s.true_ground},
                      {"false_ground", s.false_ground},
                      {"missed_ground", s.missed_ground},
                      {"true_nonground", s.true_nonground},
                      {"segmentation_ms_median", s.segmentation_ms_median}});
    }
  }
  if (!args.json_path.empty()) write_text_file(args.json_path, json.dump(2));
  return 0;
}

}  // namespace terrascope::cli
