#pragma once
// A fake V4L2 device layer for tests: cameras with scripted formats that stream generated frames
// through the same ioctl protocol a driver speaks, with failures (unplug, EIO, silence, corrupt
// frames) injected on demand, and counters to check buffer cycling. Nodes can also be video outputs
// that answer S_FMT/S_PARM and take write() the way v4l2loopback does, recording what was written.
#include "capture/v4l2_device.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <linux/videodev2.h>
#include <poll.h>
#include <sys/mman.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <deque>
#include <map>
#include <mutex>
#include <set>
#include <thread>

namespace toonface::test {

struct FakeSize {
  std::uint32_t width, height;
  std::vector<std::uint32_t> fps;
};

struct FakeFormat {
  std::uint32_t fourcc;
  std::string description;
  std::vector<FakeSize> sizes;
};

/// One ioctl as the fake saw it: the request and, for format/parameter requests, the buffer type.
struct FakeIoctl {
  unsigned long request = 0;
  std::uint32_t type = 0;
};

/// One scripted camera (or, with output, a v4l2loopback-like video output node).
struct FakeCamera {
  std::string card = "Fake Webcam";
  std::string driver = "fakevideo";
  std::string bus = "usb-fake-1";
  bool capture = true;  ///< false: a metadata node (not a capture device)
  std::vector<FakeFormat> formats;
  std::uint32_t max_buffers = 32;
  bool enumerates_sizes = true;  ///< false: ENUM_FRAMESIZES fails, S_FMT still picks a listed size
  bool present = true;
  bool busy = false;
  // Failure injection
  long lose_after_frames = -1;  ///< after this many frames DQBUF fails with lose_errno
  int lose_errno = ENODEV;
  bool qbuf_fails_when_lost = true;  ///< false: the loss shows first at the next DQBUF
  bool silent = false;               ///< streams but never delivers a frame
  std::set<long> corrupt_frames;     ///< frame numbers delivered as garbage
  std::set<long> cut_frames;         ///< MJPEG frame numbers delivered cut in half (no end marker)
  cv::Mat picture;                   ///< non-empty: every frame shows it (resized), not a flat colour
  // Counters
  long frames_delivered = 0;
  std::map<std::uint32_t, long> dequeues_per_buffer;
  int max_held_by_app = 0;  ///< most buffers the app held at once while streaming
  int open_fds = 0;
  int mapped = 0;
  std::uint32_t streaming_count = 0;
  std::uint32_t last_fps = 0;

  // Video output (v4l2loopback-like). A loopback nobody feeds yet: capture = false, output = true.
  bool output = false;          ///< announces V4L2_CAP_VIDEO_OUTPUT and read/write I/O
  bool exclusive_caps = false;  ///< exclusive_caps=1: while a writer is attached, capture only
  /// Formats S_FMT(OUTPUT) accepts; another one falls back to the first, as v4l2loopback does.
  std::vector<std::uint32_t> output_formats = {V4L2_PIX_FMT_YUYV, V4L2_PIX_FMT_YUV420, V4L2_PIX_FMT_RGB24,
                                               V4L2_PIX_FMT_BGR24};
  std::uint32_t max_output_width = 8192, max_output_height = 8192;
  std::uint32_t output_line_padding = 0;  ///< bytes added to bytesperline of packed formats
  bool page_aligned_sizeimage = true;     ///< S_FMT answers sizeimage rounded up to 4096 (v4l2loopback)
  std::uint32_t sizeimage_override = 0;   ///< non-zero: the sizeimage S_FMT answers (a buggy driver)
  long fail_write_after = -1;             ///< after this many frames write() fails with write_errno
  int write_errno = ENODEV;
  // Output record
  std::vector<std::vector<unsigned char>> written;  ///< every frame written, in order
  v4l2_pix_format output_format{};                  ///< what S_FMT(OUTPUT) agreed
  v4l2_fract output_timeperframe{1, 30};            ///< what S_PARM(OUTPUT) set
  bool writer_attached = false;
  int output_opens = 0;           ///< open_output() calls
  std::vector<FakeIoctl> ioctls;  ///< every ioctl on this node, in order
};

/// The colour of generated frame n (BGR), so tests can check decoding.
inline cv::Scalar fake_frame_colour(long n) {
  return cv::Scalar(40 + (n * 30) % 180, 120, 200 - (n * 20) % 150);
}

class FakeV4l2Device : public V4l2Device {
 public:
  std::map<std::string, FakeCamera> cameras;

  std::vector<std::string> list_nodes() override {
    std::vector<std::string> nodes;
    for (auto& [path, camera] : cameras)
      if (camera.present) nodes.push_back(path);
    return nodes;
  }

  int open_output(const std::string& path, int flags) override {
    auto it = cameras.find(path);
    if (it != cameras.end()) ++it->second.output_opens;
    return open(path, flags);
  }

  ssize_t write(int fd, const void* data, std::size_t size) override {
    State* s = state(fd);
    if (!s) return fail(EBADF);
    FakeCamera& c = *s->camera;
    if (!c.present) return fail(ENODEV);
    if (!c.output || !s->output_format_set) return fail(EINVAL);
    if (c.fail_write_after >= 0 && static_cast<long>(c.written.size()) >= c.fail_write_after)
      return fail(c.write_errno);
    // v4l2loopback: one write() is one frame, clamped to its page-aligned buffer.
    std::size_t taken = std::min<std::size_t>(size, page_align(c.output_format.sizeimage));
    const auto* bytes = static_cast<const unsigned char*>(data);
    c.written.emplace_back(bytes, bytes + taken);
    s->writer = true;
    c.writer_attached = true;
    return static_cast<ssize_t>(taken);
  }

  int open(const std::string& path, int flags) override {
    auto it = cameras.find(path);
    if (it == cameras.end() || !it->second.present) return fail(ENOENT);
    if (it->second.busy) return fail(EBUSY);
    int fd = next_fd_++;
    fds_[fd] = State{&it->second};
    ++it->second.open_fds;
    return fd;
  }

  int close(int fd) override {
    auto it = fds_.find(fd);
    if (it == fds_.end()) return fail(EBADF);
    --it->second.camera->open_fds;
    if (it->second.writer) it->second.camera->writer_attached = false;
    fds_.erase(it);
    return 0;
  }

  void* mmap(std::size_t length, int prot, int flags, int fd, std::int64_t offset) override {
    State* s = state(fd);
    if (!s) return fail_ptr(EBADF);
    std::size_t index = static_cast<std::size_t>(offset / kOffsetStep);
    if (index >= s->buffers.size() || length != s->buffers[index].data.size()) return fail_ptr(EINVAL);
    ++s->camera->mapped;
    mapped_[s->buffers[index].data.data()] = s->camera;
    return s->buffers[index].data.data();
  }

  int munmap(void* address, std::size_t length) override {
    auto it = mapped_.find(address);
    if (it == mapped_.end()) return fail(EINVAL);
    --it->second->mapped;
    mapped_.erase(it);
    return 0;
  }

  int poll(int fd, int timeout_ms) override {
    State* s = state(fd);
    if (!s) return POLLNVAL;
    if (lost(*s)) return POLLERR | POLLHUP;
    if (!s->streaming || s->queued.empty() || s->camera->silent) {
      std::this_thread::sleep_for(std::chrono::milliseconds(timeout_ms));
      return 0;
    }
    return POLLIN;
  }

  int ioctl(int fd, unsigned long request, void* arg) override {
    State* s = state(fd);
    if (!s) return fail(EBADF);
    FakeCamera& c = *s->camera;
    c.ioctls.push_back({request, buffer_type(request, arg)});
    if (c.output && is_output_request(request, arg)) return output_ioctl(*s, request, arg);
    switch (request) {
      case VIDIOC_QUERYCAP: {
        auto* cap = static_cast<v4l2_capability*>(arg);
        *cap = {};
        copy(cap->card, sizeof cap->card, c.card);
        copy(cap->driver, sizeof cap->driver, c.driver);
        copy(cap->bus_info, sizeof cap->bus_info, c.bus);
        bool fed = c.exclusive_caps && c.writer_attached;
        std::uint32_t caps = 0;
        if (c.capture || (c.output && (fed || !c.exclusive_caps)))
          caps |= V4L2_CAP_VIDEO_CAPTURE | V4L2_CAP_STREAMING;
        if (c.output && !fed) caps |= V4L2_CAP_VIDEO_OUTPUT | V4L2_CAP_READWRITE | V4L2_CAP_STREAMING;
        if (c.output) caps |= V4L2_CAP_VIDEO_M2M;  // v4l2loopback says so too
        cap->device_caps = caps ? caps : V4L2_CAP_META_CAPTURE;
        cap->capabilities = cap->device_caps | V4L2_CAP_DEVICE_CAPS;
        return 0;
      }
      case VIDIOC_ENUM_FMT: {
        auto* d = static_cast<v4l2_fmtdesc*>(arg);
        if (d->type != V4L2_BUF_TYPE_VIDEO_CAPTURE || d->index >= c.formats.size()) return fail(EINVAL);
        const FakeFormat& f = c.formats[d->index];
        d->pixelformat = f.fourcc;
        d->flags = f.fourcc == V4L2_PIX_FMT_MJPEG ? V4L2_FMT_FLAG_COMPRESSED : 0;
        copy(d->description, sizeof d->description, f.description);
        return 0;
      }
      case VIDIOC_ENUM_FRAMESIZES: {
        auto* e = static_cast<v4l2_frmsizeenum*>(arg);
        const FakeFormat* f = find_format(c, e->pixel_format);
        if (!f || !c.enumerates_sizes || e->index >= f->sizes.size()) return fail(EINVAL);
        e->type = V4L2_FRMSIZE_TYPE_DISCRETE;
        e->discrete = {f->sizes[e->index].width, f->sizes[e->index].height};
        return 0;
      }
      case VIDIOC_ENUM_FRAMEINTERVALS: {
        auto* e = static_cast<v4l2_frmivalenum*>(arg);
        const FakeSize* size = find_size(c, e->pixel_format, e->width, e->height);
        if (!size || e->index >= size->fps.size()) return fail(EINVAL);
        e->type = V4L2_FRMIVAL_TYPE_DISCRETE;
        e->discrete = {1, size->fps[e->index]};
        return 0;
      }
      case VIDIOC_S_FMT: {
        auto* f = static_cast<v4l2_format*>(arg);
        if (s->streaming || !s->buffers.empty()) return fail(EBUSY);
        const FakeFormat* format = find_format(c, f->fmt.pix.pixelformat);
        if (!format) format = &c.formats.front();  // drivers fall back instead of failing
        // Nearest size, as drivers do.
        const FakeSize* best = &format->sizes.front();
        for (const FakeSize& size : format->sizes)
          if (distance(size, f->fmt.pix) < distance(*best, f->fmt.pix)) best = &size;
        s->format = format->fourcc;
        s->width = best->width;
        s->height = best->height;
        f->fmt.pix.pixelformat = s->format;
        f->fmt.pix.width = s->width;
        f->fmt.pix.height = s->height;
        f->fmt.pix.field = V4L2_FIELD_NONE;
        f->fmt.pix.bytesperline = s->format == V4L2_PIX_FMT_YUYV ? s->width * 2 : 0;
        f->fmt.pix.sizeimage = s->width * s->height * 2;
        s->fps = best->fps.front();
        return 0;
      }
      case VIDIOC_G_PARM:
      case VIDIOC_S_PARM: {
        auto* p = static_cast<v4l2_streamparm*>(arg);
        if (request == VIDIOC_S_PARM) {
          const v4l2_fract& t = p->parm.capture.timeperframe;
          double wanted = t.numerator ? static_cast<double>(t.denominator) / t.numerator : 0.0;
          const FakeSize* size = find_size(c, s->format, s->width, s->height);
          if (size && wanted > 0.0) {
            std::uint32_t best = size->fps.front();
            for (std::uint32_t f : size->fps)
              if (std::abs(f - wanted) < std::abs(best - wanted)) best = f;
            s->fps = best;
          }
        }
        p->parm.capture.capability = V4L2_CAP_TIMEPERFRAME;
        p->parm.capture.timeperframe = {1, s->fps};
        c.last_fps = s->fps;
        return 0;
      }
      case VIDIOC_REQBUFS: {
        auto* r = static_cast<v4l2_requestbuffers*>(arg);
        if (r->memory != V4L2_MEMORY_MMAP) return fail(EINVAL);
        if (s->streaming) return fail(EBUSY);
        s->buffers.clear();
        s->queued.clear();
        r->count = std::min(r->count, c.max_buffers);
        for (std::uint32_t i = 0; i < r->count; ++i)
          s->buffers.push_back({std::vector<unsigned char>(std::size_t(s->width) * s->height * 2 + 4096)});
        return 0;
      }
      case VIDIOC_QUERYBUF: {
        auto* b = static_cast<v4l2_buffer*>(arg);
        if (b->index >= s->buffers.size()) return fail(EINVAL);
        b->length = static_cast<std::uint32_t>(s->buffers[b->index].data.size());
        b->m.offset = b->index * kOffsetStep;
        return 0;
      }
      case VIDIOC_QBUF: {
        auto* b = static_cast<v4l2_buffer*>(arg);
        if (lost(*s) && c.qbuf_fails_when_lost) return fail(c.lose_errno);
        if (b->index >= s->buffers.size() || s->buffers[b->index].queued) return fail(EINVAL);
        s->buffers[b->index].queued = true;
        s->queued.push_back(b->index);
        return 0;
      }
      case VIDIOC_DQBUF: {
        auto* b = static_cast<v4l2_buffer*>(arg);
        if (lost(*s)) return fail(c.lose_errno);
        if (!s->streaming || s->queued.empty() || c.silent) return fail(EAGAIN);
        std::uint32_t index = s->queued.front();
        s->queued.pop_front();
        s->buffers[index].queued = false;
        std::size_t bytes = fill(*s, s->buffers[index].data, c.frames_delivered);
        ++c.frames_delivered;
        ++c.dequeues_per_buffer[index];
        c.max_held_by_app = std::max(c.max_held_by_app, held_by_app(*s));
        b->index = index;
        b->bytesused = static_cast<std::uint32_t>(bytes);
        b->flags = V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC;
        timespec now{};
        clock_gettime(CLOCK_MONOTONIC, &now);
        b->timestamp = {now.tv_sec, now.tv_nsec / 1000};
        return 0;
      }
      case VIDIOC_STREAMON:
        if (s->buffers.empty()) return fail(EINVAL);
        s->streaming = true;
        ++c.streaming_count;
        return 0;
      case VIDIOC_STREAMOFF:
        if (lost(*s)) return fail(c.lose_errno);
        s->streaming = false;
        s->queued.clear();
        for (auto& buffer : s->buffers) buffer.queued = false;
        return 0;
      default:
        return fail(ENOTTY);
    }
  }

  /// Buffers currently held by the application on \p path's open descriptor (streaming only).
  int held_by_app_now() const {
    int most = 0;
    for (const auto& [fd, s] : fds_)
      if (s.streaming) most = std::max(most, held_by_app(s));
    return most;
  }

 private:
  static constexpr std::uint32_t kOffsetStep = 0x100000;
  struct Buffer {
    std::vector<unsigned char> data;
    bool queued = false;
  };
  struct State {
    FakeCamera* camera = nullptr;
    std::uint32_t format = 0, width = 0, height = 0, fps = 30;
    std::vector<Buffer> buffers;
    std::deque<std::uint32_t> queued;
    bool streaming = false;
    bool output_format_set = false;  ///< S_FMT(OUTPUT) done on this descriptor
    bool writer = false;             ///< wrote a frame (the loopback's writer)
  };

  static std::uint32_t buffer_type(unsigned long request, void* arg) {
    switch (request) {
      case VIDIOC_S_FMT:
      case VIDIOC_G_FMT:
      case VIDIOC_TRY_FMT:
        return static_cast<v4l2_format*>(arg)->type;
      case VIDIOC_S_PARM:
      case VIDIOC_G_PARM:
        return static_cast<v4l2_streamparm*>(arg)->type;
      default:
        return 0;
    }
  }
  static bool is_output_request(unsigned long request, void* arg) {
    return buffer_type(request, arg) == V4L2_BUF_TYPE_VIDEO_OUTPUT;
  }
  static std::size_t page_align(std::size_t bytes) { return (bytes + 4095) / 4096 * 4096; }

  /// S_FMT/G_FMT/TRY_FMT/S_PARM/G_PARM on the OUTPUT type, answered as v4l2loopback does.
  int output_ioctl(State& s, unsigned long request, void* arg) {
    FakeCamera& c = *s.camera;
    if (!c.present) return fail(ENODEV);
    switch (request) {
      case VIDIOC_S_FMT:
      case VIDIOC_TRY_FMT: {
        if (c.writer_attached && !s.writer) return fail(EBUSY);  // another program feeds it
        v4l2_pix_format& p = static_cast<v4l2_format*>(arg)->fmt.pix;
        if (std::find(c.output_formats.begin(), c.output_formats.end(), p.pixelformat) ==
            c.output_formats.end())
          p.pixelformat = c.output_formats.front();
        p.width = std::min(p.width ? p.width : 640u, c.max_output_width);
        p.height = std::min(p.height ? p.height : 480u, c.max_output_height);
        bool planar = p.pixelformat == V4L2_PIX_FMT_YUV420 || p.pixelformat == V4L2_PIX_FMT_YVU420;
        std::uint32_t depth = planar ? 12 : (p.pixelformat == V4L2_PIX_FMT_YUYV ? 16 : 24);
        if (planar) {
          p.bytesperline = p.width;  // the Y plane's
          p.sizeimage = p.width * p.height * depth / 8;
        } else {
          p.bytesperline = p.width * depth / 8 + c.output_line_padding;
          p.sizeimage = p.bytesperline * p.height;
        }
        if (c.page_aligned_sizeimage) p.sizeimage = static_cast<std::uint32_t>(page_align(p.sizeimage));
        if (c.sizeimage_override) p.sizeimage = c.sizeimage_override;
        p.field = V4L2_FIELD_NONE;
        p.colorspace = V4L2_COLORSPACE_SRGB;
        if (request == VIDIOC_S_FMT) {
          c.output_format = p;
          s.output_format_set = true;
        }
        return 0;
      }
      case VIDIOC_G_FMT:
        static_cast<v4l2_format*>(arg)->fmt.pix = c.output_format;
        return 0;
      case VIDIOC_S_PARM:
      case VIDIOC_G_PARM: {
        auto* p = static_cast<v4l2_streamparm*>(arg);
        if (request == VIDIOC_S_PARM) {
          const v4l2_fract& t = p->parm.output.timeperframe;
          if (t.numerator < 1 || t.denominator < 1) return fail(EINVAL);
          c.output_timeperframe = t;
        }
        p->parm.output.capability = V4L2_CAP_TIMEPERFRAME;
        p->parm.output.timeperframe = c.output_timeperframe;
        return 0;
      }
      default:
        return fail(ENOTTY);
    }
  }

  static int held_by_app(const State& s) { return static_cast<int>(s.buffers.size() - s.queued.size()); }
  static bool lost(const State& s) {
    return !s.camera->present ||
           (s.camera->lose_after_frames >= 0 && s.camera->frames_delivered >= s.camera->lose_after_frames);
  }
  static int fail(int error) {
    errno = error;
    return -1;
  }
  static void* fail_ptr(int error) {
    errno = error;
    return MAP_FAILED;
  }
  static void copy(unsigned char* to, std::size_t capacity, const std::string& text) {
    std::strncpy(reinterpret_cast<char*>(to), text.c_str(), capacity - 1);
  }
  static const FakeFormat* find_format(const FakeCamera& c, std::uint32_t fourcc) {
    for (const FakeFormat& f : c.formats)
      if (f.fourcc == fourcc) return &f;
    return nullptr;
  }
  static const FakeSize* find_size(const FakeCamera& c, std::uint32_t fourcc, std::uint32_t w,
                                   std::uint32_t h) {
    const FakeFormat* f = find_format(c, fourcc);
    if (!f) return nullptr;
    for (const FakeSize& s : f->sizes)
      if (s.width == w && s.height == h) return &s;
    return nullptr;
  }
  static long distance(const FakeSize& s, const v4l2_pix_format& p) {
    return std::labs(long(s.width) - long(p.width)) + std::labs(long(s.height) - long(p.height));
  }
  State* state(int fd) {
    auto it = fds_.find(fd);
    return it == fds_.end() ? nullptr : &it->second;
  }

  /// Writes frame n into a buffer as the negotiated format; returns bytesused.
  static std::size_t fill(const State& s, std::vector<unsigned char>& data, long n) {
    if (s.camera->corrupt_frames.count(n)) {
      std::fill(data.begin(), data.begin() + 64, 0xAB);
      return 64;
    }
    cv::Mat bgr(int(s.height), int(s.width), CV_8UC3, fake_frame_colour(n));
    if (!s.camera->picture.empty()) cv::resize(s.camera->picture, bgr, bgr.size(), 0.0, 0.0, cv::INTER_AREA);
    if (s.format == V4L2_PIX_FMT_MJPEG) {
      std::vector<unsigned char> jpeg;
      cv::imencode(".jpg", bgr, jpeg, {cv::IMWRITE_JPEG_QUALITY, 95});
      if (s.camera->cut_frames.count(n)) jpeg.resize(jpeg.size() / 2);
      std::copy(jpeg.begin(), jpeg.end(), data.begin());
      return jpeg.size();
    }
    // YUYV through OpenCV's BGR->I420 (the same BT.601 coefficients as its YUV2BGR_YUYV): Y plane,
    // then the quarter-size U and V planes.
    cv::Mat i420;
    cv::cvtColor(bgr, i420, cv::COLOR_BGR2YUV_I420);
    const unsigned char* y_plane = i420.ptr<unsigned char>();
    const unsigned char* u_plane = y_plane + s.width * s.height;
    const unsigned char* v_plane = u_plane + s.width * s.height / 4;
    std::size_t k = 0;
    for (std::uint32_t y = 0; y < s.height; ++y)
      for (std::uint32_t x = 0; x < s.width; x += 2) {
        std::size_t chroma = (y / 2) * (s.width / 2) + x / 2;
        data[k++] = y_plane[y * s.width + x];
        data[k++] = u_plane[chroma];
        data[k++] = y_plane[y * s.width + x + 1];
        data[k++] = v_plane[chroma];
      }
    return k;
  }

  int next_fd_ = 100;
  std::map<int, State> fds_;
  std::map<void*, FakeCamera*> mapped_;
};

/// A typical USB webcam: MJPEG up to 1280x720@30, YUYV 640x480@30 but 1280x720 only @10.
inline FakeCamera typical_webcam() {
  FakeCamera c;
  c.card = "HD Webcam C525";
  c.driver = "uvcvideo";
  c.formats = {
      {V4L2_PIX_FMT_YUYV, "YUYV 4:2:2", {{640, 480, {30, 15}}, {320, 240, {30}}, {1280, 720, {10}}}},
      {V4L2_PIX_FMT_MJPEG, "Motion-JPEG", {{640, 480, {30, 15}}, {1280, 720, {30}}, {320, 240, {30}}}},
  };
  return c;
}

}  // namespace toonface::test
