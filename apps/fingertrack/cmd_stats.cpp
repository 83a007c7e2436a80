#include <cstdio>

#include "commands.h"
#include "progress.h"
#include "fingertrack/io/formats.h"
#include "fingertrack/core/stats.h"

namespace ft::cli {

namespace {
struct StatsArgs {
  std::string file, compare, body = "Hand";
  bool markdown = false;
};
}  // namespace

void add_stats(CLI::App& app, Runner& run) {
  auto a = std::make_shared<StatsArgs>();
  auto* c = app.add_subcommand("stats", "Motion statistics of a labelled take (fingertip distances to the back of the hand, "
                                        "tip-to-tip distances, speeds, accelerations), optionally beside another take's, to "
                                        "compare the simulator with a real capture.");
  c->add_option("file", a->file, "a labelled take with fingertip markers and a rigid body")->required();
  c->add_option("--compare", a->compare, "a second take to show beside it (e.g. a real capture)");
  c->add_option("--rigid-body", a->body, "name of the rigid body");
  c->add_flag("--markdown", a->markdown, "print a Markdown table");
  c->callback([a, &run]() {
    run = [a]() {
      ReadOptions o;
      o.rigid_body_name = a->body;
      const auto s1 = realism_stats(read_take_shown("stats", a->file, o), a->body);
      RealismStats s2;
      const bool two = !a->compare.empty();
      if (two) s2 = realism_stats(read_take_shown("stats", a->compare, o), a->body);
      auto cell = [](const Summary& s) {
        char b[96];
        std::snprintf(b, sizeof b, "%.0f ± %.0f [%.0f, %.0f]", s.mean, s.sd, s.p5, s.p95);
        return std::string(b);
      };
      if (a->markdown) {
        std::printf("| statistic | %s |%s\n|---|---|%s\n", a->file.c_str(), two ? (" " + a->compare + " |").c_str() : "",
                    two ? "---|" : "");
        for (const auto& k : s1.order)
          std::printf("| %s | %s |%s\n", k.c_str(), cell(s1.rows.at(k)).c_str(),
                      two && s2.rows.count(k) ? (" " + cell(s2.rows.at(k)) + " |").c_str() : "");
      } else {
        std::printf("mean ± sd [p5, p95]\n%-36s %-28s %s\n", "statistic", "take", two ? "compared take" : "");
        for (const auto& k : s1.order)
          std::printf("%-36s %-28s %s\n", k.c_str(), cell(s1.rows.at(k)).c_str(),
                      two && s2.rows.count(k) ? cell(s2.rows.at(k)).c_str() : "");
      }
      return 0;
    };
  });
}

}  // namespace ft::cli
