#include "app/scripted_run.hpp"

#include <QApplication>
#include <QTimer>
#include <cstdio>
#include <memory>
#include <tuple>

namespace terrascope::app {

void print_shown(const ui::MainWindow& w) {
  std::printf("shown: batch %lld  voxels %zu\n", static_cast<long long>(w.shown_batch().value_or(-1)),
              w.shown_voxels());
  std::fflush(stdout);
}

namespace {

struct RunState {
  ui::MainWindow& window;
  ScriptedRunOptions options;
  bool seeking = false;  // a seek was asked for: the next view shown is the one to save
  bool saving = false;

  void save() {
    if (saving) return;
    saving = true;
    QTimer::singleShot(300, &window, [this] {  // let the last frame draw
      const bool ok = window.grab().save(QString::fromStdString(options.screenshot));
      print_shown(window);
      if (!ok) std::fprintf(stderr, "terrascope: cannot write %s\n", options.screenshot.c_str());
      QApplication::exit(ok ? 0 : 1);
    });
  }

  double end_s() const {
    const ui::SessionInfo& info = window.session()->info();
    return static_cast<double>(info.end_ns - info.begin_ns) * 1e-9;
  }

  void seek() {
    double t = *options.seek_s;
    if (t > end_s()) {
      std::fprintf(stderr, "terrascope: --seek %.2f s is past the end of the log (%.2f s): showing the end\n", t,
                   end_s());
      t = end_s();
    }
    seeking = true;
    window.seek_seconds(t);
  }

  // The end of the log, or the first view of a map file (which has no playback to finish).
  void reached_the_end() {
    print_shown(window);
    if (options.seek_s && !seeking) {
      seek();
    } else {
      save();
    }
  }
};

void start_watchdog(const std::shared_ptr<RunState>& run) {
  using Progress = std::tuple<const void*, std::optional<std::int64_t>, std::size_t, std::int64_t>;
  auto* timer = new QTimer(&run->window);
  auto last = std::make_shared<Progress>();
  auto still_s = std::make_shared<double>(0.0);
  QObject::connect(timer, &QTimer::timeout, &run->window, [run, last, still_s] {
    const ui::MainWindow& w = run->window;
    const Progress now{w.session(), w.shown_batch(), w.shown_voxels(), w.session() ? w.session()->processed_ns() : 0};
    *still_s = now == *last ? *still_s + 1.0 : 0.0;
    *last = now;
    if (*still_s < run->options.watchdog_s) return;
    std::fprintf(stderr,
                 "terrascope: the scripted run made no progress for %.0f s (%s, batch %lld shown): giving up "
                 "without a screenshot\n",
                 run->options.watchdog_s, w.session() ? "a session open" : "nothing open",
                 static_cast<long long>(w.shown_batch().value_or(-1)));
    QApplication::exit(1);
  });
  timer->start(1000);
}

}  // namespace

void start_scripted_run(ui::MainWindow& window, const ScriptedRunOptions& options) {
  auto run = std::make_shared<RunState>(RunState{window, options});
  QObject::connect(&window, &ui::MainWindow::error_reported, &window, [] { QApplication::exit(1); });
  start_watchdog(run);
  if (options.live) {
    QTimer::singleShot(static_cast<int>(options.live_s * 1000), &window, [run] { run->save(); });
    return;
  }
  QObject::connect(&window, &ui::MainWindow::playback_finished, &window, [run] { run->reached_the_end(); });
  QObject::connect(&window, &ui::MainWindow::past_shown, &window, [run] {
    if (run->seeking) {
      run->save();
    } else if (run->window.session() != nullptr && run->window.session()->info().view_only) {
      run->reached_the_end();
    }
  });
}

}  // namespace terrascope::app
