#include <cstdio>
#include <filesystem>
#include <fstream>

#include "commands.h"
#include "fingertrack/render/render.h"
#include "fingertrack/train/sweep.h"

namespace ft::cli {

namespace {
struct SweepArgs {
  std::string preset, out = "sweep";
  double seconds = 0;
  int threads = 1;
  uint64_t seed = 1;
};
}  // namespace

void add_sweep(CLI::App& app, Runner& run) {
  auto a = std::make_shared<SweepArgs>();
  auto* c = app.add_subcommand("sweep", "Rerun the paper's comparisons on one simulated hand (14,400 training and 3,600 test "
                                        "frames, random split): fig3 (batch sizes), fig4 (hidden layers, activations, "
                                        "optimisers), table1 (its 16 runs). Writes CSV, a Markdown table and PNG plots.");
  c->add_option("--preset", a->preset, "fig3, fig4 or table1")->required()->check(CLI::IsMember({"fig3", "fig4", "table1"}));
  c->add_option("--seconds-per-run", a->seconds, "training time per run (default: 20 s for fig3/fig4, 30 s for table1)");
  c->add_option("-o,--output", a->out, "directory for the results");
  c->add_option("--threads", a->threads, "LibTorch threads");
  c->add_option("--seed", a->seed, "seed of the simulated hand and the runs");
  c->callback([a, &run]() {
    run = [a]() {
      const double sec = a->seconds > 0 ? a->seconds : a->preset == "table1" ? 30 : 20;
      auto runs = train::sweep_runs(a->preset, sec);
      train::run_sweep(runs, a->seed, a->threads);
      std::filesystem::create_directories(a->out);
      const std::string base = a->out + "/" + a->preset;
      {
        std::ofstream csv(base + ".csv");
        csv << "run,hidden,activation,optimizer,lr,batch,seconds,epochs,cm_per_frame,mm_per_joint,paper_cm_per_frame\n";
        for (const auto& r : runs)
          csv << '"' << r.name << "\"," << r.cfg.hidden.size() << ',' << activation_name(r.cfg.activation) << ','
              << r.cfg.optimizer << ',' << r.cfg.lr << ',' << (r.cfg.batch == 0 ? 14400 : r.cfg.batch) << ',' << r.result.seconds
              << ',' << r.result.epochs << ',' << r.final_cm << ',' << r.final_cm / 15 * 10 << ','
              << (r.paper_cm > 0 ? std::to_string(r.paper_cm) : "") << '\n';
        std::ofstream curves(base + "-curves.csv");
        curves << "run,seconds,epoch,train_loss,cm_per_frame\n";
        for (const auto& r : runs)
          for (const auto& p : r.result.curve)
            curves << '"' << r.name << "\"," << p.seconds << ',' << p.epoch << ',' << p.train_loss << ',' << p.val << '\n';
      }
      std::ofstream md(base + ".md");
      md << "| run | batch | hidden | activation | optimiser | epochs | cm per frame (ours, " << sec
         << " s) | mm per joint | paper (cm per frame) |\n|---|---|---|---|---|---|---|---|---|\n";
      for (const auto& r : runs) {
        char line[512];
        std::snprintf(line, sizeof line, "| %s | %s | %zu | %s | %s | %d | %.3f | %.2f | %s |\n", r.name.c_str(),
                      r.cfg.batch == 0 ? "full" : std::to_string(r.cfg.batch).c_str(), r.cfg.hidden.size(),
                      activation_name(r.cfg.activation).c_str(), r.cfg.optimizer.c_str(), r.result.epochs, r.final_cm,
                      r.final_cm / 15 * 10, r.paper_cm > 0 ? (std::to_string(r.paper_cm).substr(0, 5)).c_str() : "–");
        md << line;
        std::printf("%s", line);
      }
      std::vector<render::Series> series;
      for (const auto& r : runs) {
        render::Series s{r.name, {}, {}};
        for (const auto& p : r.result.curve) s.x.push_back(p.seconds), s.y.push_back(p.val);
        series.push_back(std::move(s));
      }
      render::line_plot_png(base + ".png", "paper " + a->preset + ": test error against training time", "training time (s)",
                            "cm per frame (log)", series);
      std::printf("wrote %s.csv, %s-curves.csv, %s.md, %s.png\n", base.c_str(), base.c_str(), base.c_str(), base.c_str());
      return 0;
    };
  });
}

}  // namespace ft::cli
