#pragma once
/// \file frame_loop.h
/// \brief The one frame loop of every puppeteering command: feed -> (tracker -> solver) -> hooks ->
/// avatar drive -> render -> sinks, with stage timers and one report.
#include "pipeline/avatar_loading.h"
#include "pipeline/avatar_view.h"
#include "pipeline/feeds.h"
#include "pipeline/puppeteer.h"
#include "pipeline/sink.h"
#include "pipeline/stage_times.h"

#include <nlohmann/json.hpp>

#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace toonface {

/// \brief Where a command hooks into the loop (live: keys, pause, the panel's filter; every hook optional).
struct LoopHooks {
  std::function<bool()> keep_going;                       ///< before each frame: false ends the loop
  std::function<void()> idle;                             ///< a live feed had no new frame this time
  std::function<bool(const FeedFrame&)> skip;             ///< true: drop this frame unprocessed (paused)
  std::function<void(FaceFrame&, double time_s)> adjust;  ///< after solving, before the drive
  std::function<void(const PipelineFrame&)> after_frame;  ///< after the sinks
};

/// \brief A sink that stopped during the run.
struct SinkFailure {
  std::string key;      ///< the sink's report key
  long frame = 0;       ///< the frame it failed on
  std::string message;  ///< why
};

/// \brief What a run of the loop did.
struct LoopResult {
  long frames = 0, tracked = 0;    ///< frames processed, and tracked among them
  long skipped = 0;                ///< frames dropped by LoopHooks::skip
  double seconds = 0;              ///< wall time of the loop
  double cpu_ms_per_frame = 0;     ///< process CPU time of run() (every thread) per processed frame
  StageTimes stages;               ///< decode, track, solve, render, and each sink's stage
  std::vector<double> latency_ms;  ///< arrival -> rendered (or solved, without render), per frame
  /// Process CPU time (every thread: capture, pipeline, outputs) from the end of one frame to the end of
  /// the next, per frame after the first: what each frame costs the machine.
  std::vector<double> cpu_ms;
  std::vector<SinkFailure> failures;
};

/// \brief Runs frames through the pipeline.
///
/// Represents: one stream's run: a feed, the puppeteer that tracks its camera frames (none when the feed
/// gives solved faces), the avatar and its view, the sinks. Requires: everything given outlives the loop;
/// one thread. Ensures: each frame is solved once, adjusted by the hooks, driven once and given to every
/// sink in order; the render runs only when a sink wants the image (or render_always); a sink that throws
/// is closed, reported in LoopResult::failures (with a one-line warning on stderr) and skipped afterwards.
class FrameLoop {
 public:
  /// \p puppeteer may be null when feeds give solved faces; \p view null when nothing renders.
  /// \p label prefixes warnings ("replay", "live").
  FrameLoop(std::string label, Puppeteer* puppeteer, const Avatar& avatar, AvatarView* view);

  /// \brief Adds a sink; the loop owns it. \return it, for the caller's own controls (e.g. recording takes).
  template <class S>
  S& add_sink(std::unique_ptr<S> sink) {
    S& ref = *sink;
    sinks_.push_back(std::move(sink));
    active_.push_back(true);
    return ref;
  }
  LoopHooks& hooks() { return hooks_; }
  /// \brief Renders every frame even when no sink wants the image (benchmarks, the latency of live).
  void set_render_always(bool on) { render_always_ = on; }

  /// \brief Processes one step of \p feed. \return false at the end of the stream or when keep_going says
  /// so. \throw what the feed or the puppeteer throw (not the sinks: see the class).
  bool step(FrameFeed& feed);
  /// \brief step() until it returns false, then closes the sinks. \return the run's figures.
  const LoopResult& run(FrameFeed& feed);
  /// \brief Closes every sink (idempotent).
  void close() noexcept;

  const LoopResult& result() const { return result_; }
  /// \brief The last processed frame (empty before the first).
  const PipelineFrame& last() const { return last_; }
  /// \brief Common report keys: frames, frames_tracked, fps, cpu_ms_per_frame, stages, latency, outputs.
  nlohmann::json report() const;
  /// \brief "N frames, M tracked (P%), F fps; ms median decode .. track .. solve .. render .. encode ..".
  std::string summary() const;

 private:
  bool any_sink_wants_image() const;

  std::string label_;
  FrameFeed* feed_ = nullptr;  // the last one stepped, for its report keys
  Puppeteer* puppeteer_;
  const Avatar& avatar_;
  AvatarView* view_;
  std::vector<std::unique_ptr<Sink>> sinks_;
  std::vector<bool> active_;
  LoopHooks hooks_;
  bool render_always_ = false;
  bool closed_ = false;
  LoopResult result_;
  PipelineFrame last_;
  double cpu_ms_ = 0;        // process CPU time of run()
  double last_cpu_ms_ = -1;  // process CPU time at the end of the last frame
};

}  // namespace toonface
