// The frame loop (see frame_loop.h).
#include "pipeline/frame_loop.h"

#include <chrono>
#include <cstdio>
#include <ctime>
#include <exception>

namespace toonface {

namespace {

using Clock = std::chrono::steady_clock;

double ms_since(Clock::time_point t) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t).count();
}

double process_cpu_ms() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return double(t.tv_sec) * 1e3 + double(t.tv_nsec) * 1e-6;
}

}  // namespace

FrameLoop::FrameLoop(std::string label, Puppeteer* puppeteer, const Avatar& avatar, AvatarView* view)
    : label_(std::move(label)), puppeteer_(puppeteer), avatar_(avatar), view_(view) {}

bool FrameLoop::any_sink_wants_image() const {
  for (size_t i = 0; i < sinks_.size(); ++i)
    if (active_[i] && sinks_[i]->wants_image()) return true;
  return false;
}

bool FrameLoop::step(FrameFeed& feed) {
  feed_ = &feed;
  if (hooks_.keep_going && !hooks_.keep_going()) return false;
  const auto start = Clock::now();
  std::optional<FeedFrame> in = feed.next();
  const double next_ms = ms_since(start);
  if (!in) {
    if (feed.ended()) return false;
    if (hooks_.idle) hooks_.idle();
    return true;
  }
  if (hooks_.skip && hooks_.skip(*in)) {
    ++result_.skipped;
    return true;
  }
  StageTimes& stages = result_.stages;
  if (feed.decodes()) stages.add("decode", next_ms);

  PipelineFrame out;
  out.index = in->frame.index;
  out.time_s = in->frame.timestamp_s;
  out.camera = in->frame.image;
  if (in->face) {
    out.face = std::move(*in->face);
  } else {
    if (!puppeteer_) throw std::logic_error("frame loop: camera frames need a puppeteer");
    out.face = puppeteer_->process(out.camera, out.time_s);
    stages.add("track", out.face.track_ms);
    stages.add("solve", out.face.solve_ms);
  }
  auto t = Clock::now();
  if (hooks_.adjust) hooks_.adjust(out.face, out.time_s);
  out.avatar_weights = drive_weights(avatar_, out.face.arkit);
  if (!in->face) stages.add("solve", ms_since(t));

  if (view_ && (render_always_ || any_sink_wants_image())) {
    t = Clock::now();
    out.image =
        view_->render(out.avatar_weights, out.face.arkit, out.face.pose, out.camera, out.face.landmarks);
    out.avatar = view_->avatar_image();
    stages.add("render", ms_since(t));
  }
  if (in->frame.arrival != CaptureClock::time_point{})
    result_.latency_ms.push_back(ms_between(in->frame.arrival, CaptureClock::now()));

  for (size_t i = 0; i < sinks_.size(); ++i) {
    if (!active_[i]) continue;
    t = Clock::now();
    try {
      sinks_[i]->write(out);
    } catch (const std::exception& e) {
      active_[i] = false;
      sinks_[i]->close();
      result_.failures.push_back({sinks_[i]->key(), out.index, e.what()});
      std::fprintf(stderr, "%s: warning: output '%s' stopped at frame %ld: %s; the other outputs go on\n",
                   label_.c_str(), sinks_[i]->key().c_str(), out.index, e.what());
    }
    stages.add(sinks_[i]->stage(), ms_since(t));
  }
  stages.end_frame();
  const double cpu_now = process_cpu_ms();
  if (last_cpu_ms_ >= 0) result_.cpu_ms.push_back(cpu_now - last_cpu_ms_);
  last_cpu_ms_ = cpu_now;
  ++result_.frames;
  result_.tracked += out.face.tracked;
  last_ = std::move(out);
  if (hooks_.after_frame) hooks_.after_frame(last_);
  return true;
}

const LoopResult& FrameLoop::run(FrameFeed& feed) {
  const auto start = Clock::now();
  const double cpu_start = process_cpu_ms();
  try {
    while (step(feed)) {
    }
  } catch (...) {
    close();
    throw;
  }
  result_.seconds = std::chrono::duration<double>(Clock::now() - start).count();
  cpu_ms_ = process_cpu_ms() - cpu_start;
  close();
  return result_;
}

void FrameLoop::close() noexcept {
  if (closed_) return;
  closed_ = true;
  for (auto& sink : sinks_) sink->close();
  result_.cpu_ms_per_frame = result_.frames > 0 ? cpu_ms_ / double(result_.frames) : 0.0;
}

nlohmann::json FrameLoop::report() const {
  const LoopResult& r = result_;
  const double fps = r.seconds > 0 ? double(r.frames) / r.seconds : 0.0;
  nlohmann::json outputs = nlohmann::json::object();
  for (size_t i = 0; i < sinks_.size(); ++i) {
    nlohmann::json s = sinks_[i]->report();
    for (const SinkFailure& f : r.failures)
      if (f.key == sinks_[i]->key()) s["failed"] = {{"frame", f.frame}, {"message", f.message}};
    outputs[sinks_[i]->key()] = s;
  }
  nlohmann::json out = {{"frames", r.frames},
                        {"frames_tracked", r.tracked},
                        {"fps", fps},
                        {"cpu_ms_per_frame", r.cpu_ms_per_frame},
                        {"stages", r.stages.json()},
                        {"outputs", outputs},
                        {"outputs_failed", r.failures.size()}};
  if (!r.latency_ms.empty()) {
    out["latency_ms_median"] = percentile(r.latency_ms, 0.5);
    out["latency_ms_p95"] = percentile(r.latency_ms, 0.95);
  }
  if (!r.cpu_ms.empty()) {
    out["cpu_ms_median"] = percentile(r.cpu_ms, 0.5);
    out["cpu_ms_p95"] = percentile(r.cpu_ms, 0.95);
  }
  if (r.skipped > 0) out["frames_skipped"] = r.skipped;
  if (feed_) {
    const nlohmann::json feed_keys = feed_->report();  // items() refers to it: keep it alive
    for (const auto& [key, value] : feed_keys.items()) out[key] = value;
  }
  return out;
}

std::string FrameLoop::summary() const {
  const LoopResult& r = result_;
  char buf[256];
  std::snprintf(buf, sizeof buf, "%ld frames, %ld tracked (%.1f%%), %.1f fps; ms median", r.frames, r.tracked,
                r.frames ? 100.0 * double(r.tracked) / double(r.frames) : 0.0,
                r.seconds > 0 ? double(r.frames) / r.seconds : 0.0);
  std::string s = buf;
  for (const char* stage : {"decode", "track", "solve", "render", "encode", "display"}) {
    if (r.stages.samples(stage).empty()) continue;
    std::snprintf(buf, sizeof buf, " %s %.2f", stage, r.stages.median(stage));
    s += buf;
  }
  return s;
}

}  // namespace toonface
