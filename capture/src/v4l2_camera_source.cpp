// A V4L2 camera streaming into a few mmap'ed buffers; every device call goes through V4l2Device.
#include "capture/v4l2_camera_source.h"

#include "capture/fit_size.h"
#include "capture/jpeg_decoder.h"
#include "capture/yuyv.h"
#include "v4l2_query.h"

#include <opencv2/imgproc.hpp>

#include <fcntl.h>
#include <linux/videodev2.h>
#include <poll.h>
#include <sys/mman.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <stdexcept>
#include <thread>

namespace toonface {

namespace {

std::string errno_text(int error) { return std::strerror(error); }

std::string open_failure(const std::string& path, int error) {
  switch (error) {
    case ENOENT:
    case ENODEV:
    case ENXIO:
      return "camera " + path + " not found (unplugged?)";
    case EBUSY:
      return "camera " + path + " is busy (another program is using it)";
    case EACCES:
    case EPERM:
      return "no permission to open camera " + path + " (is the user in the 'video' group?)";
    default:
      return "cannot open camera " + path + ": " + errno_text(error);
  }
}

}  // namespace

V4l2CameraSource::V4l2CameraSource(std::shared_ptr<V4l2Device> device, std::string path,
                                   CameraRequest request)
    : device_(std::move(device)), path_(std::move(path)), request_(request) {
  info_.name = path_;
}

V4l2CameraSource::~V4l2CameraSource() { release(); }

namespace {

bool is_jpeg(std::uint32_t fourcc) { return fourcc == V4L2_PIX_FMT_MJPEG || fourcc == V4L2_PIX_FMT_JPEG; }

}  // namespace

void V4l2CameraSource::open() {
  release();
  interrupted_ = false;
  end_ = {};
  delivered_ = 0;
  corrupt_frames_ = 0;
  lost_after_this_frame_ = false;
  if (request_.buffers < 2) throw std::invalid_argument("a camera needs at least 2 buffers");
  if (request_.timeout_ms <= 0) throw std::invalid_argument("camera timeout must be > 0 ms");
  fit_size({1, 1}, request_.fit);  // a negative fit is std::invalid_argument
  fd_ = device_->open(path_, O_RDWR | O_NONBLOCK);
  if (fd_ < 0) throw std::runtime_error(open_failure(path_, errno));
  try {
    std::optional<CameraInfo> camera = detail::describe_camera(*device_, fd_, path_);
    if (!camera) throw std::runtime_error(path_ + " is not a video capture device");
    format_ = choose_camera_format(*camera, request_);

    v4l2_format format{};
    format.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    format.fmt.pix.width = static_cast<std::uint32_t>(format_.width);
    format.fmt.pix.height = static_cast<std::uint32_t>(format_.height);
    format.fmt.pix.pixelformat = format_.fourcc;
    format.fmt.pix.field = V4L2_FIELD_ANY;
    if (device_->ioctl(fd_, VIDIOC_S_FMT, &format) < 0)
      throw std::runtime_error("camera " + path_ + " refused format " + fourcc_to_string(format_.fourcc) +
                               " " + std::to_string(format_.width) + "x" + std::to_string(format_.height) +
                               ": " + errno_text(errno));
    // The driver may adjust what was asked: keep what it agreed to.
    format_.fourcc = format.fmt.pix.pixelformat;
    format_.width = static_cast<int>(format.fmt.pix.width);
    format_.height = static_cast<int>(format.fmt.pix.height);
    if (!is_decodable_format(format_.fourcc) || format_.width <= 0 || format_.height <= 0)
      throw std::runtime_error("camera " + path_ + " switched to format " + fourcc_to_string(format_.fourcc) +
                               " " + std::to_string(format_.width) + "x" + std::to_string(format_.height) +
                               ", which toonface cannot decode");
    if (format_.fourcc == V4L2_PIX_FMT_YUYV && format_.width % 2 != 0)
      throw std::runtime_error("camera " + path_ + " gave YUYV with an odd width (" +
                               std::to_string(format_.width) + "), which is not 4:2:2");
    int bytes_per_pixel = format_.fourcc == V4L2_PIX_FMT_YUYV ? 2 : 3;
    bytes_per_line_ = static_cast<int>(format.fmt.pix.bytesperline);
    if (bytes_per_line_ < format_.width * bytes_per_pixel) bytes_per_line_ = format_.width * bytes_per_pixel;

    v4l2_streamparm parm{};
    parm.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    if (device_->ioctl(fd_, VIDIOC_G_PARM, &parm) == 0) {
      if (format_.fps > 0.0 && (parm.parm.capture.capability & V4L2_CAP_TIMEPERFRAME)) {
        parm.parm.capture.timeperframe = {1000,
                                          static_cast<std::uint32_t>(std::lround(format_.fps * 1000.0))};
        device_->ioctl(fd_, VIDIOC_S_PARM, &parm);  // a refused rate keeps the driver's own
      }
      const v4l2_fract& period = parm.parm.capture.timeperframe;
      if (period.numerator > 0 && period.denominator > 0)
        format_.fps = static_cast<double>(period.denominator) / period.numerator;
    }
    setup_buffers();
    info_.name = camera->name + " (" + path_ + ")";
    info_.native_size = {format_.width, format_.height};
    if (is_jpeg(format_.fourcc)) {
      if (!jpeg_) jpeg_ = std::make_unique<JpegDecoder>();
      info_.size = JpegDecoder::decoded_size(info_.native_size, request_.fit);
    } else if (format_.fourcc == V4L2_PIX_FMT_YUYV) {
      info_.size = yuyv_output_size(info_.native_size, request_.fit);
    } else {
      info_.size = fit_size(info_.native_size, request_.fit);
    }
    info_.fps = format_.fps;
    info_.frame_count.reset();
  } catch (...) {
    release();
    throw;
  }
}

void V4l2CameraSource::setup_buffers() {
  v4l2_requestbuffers request{};
  request.count = static_cast<std::uint32_t>(request_.buffers);
  request.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  request.memory = V4L2_MEMORY_MMAP;
  if (device_->ioctl(fd_, VIDIOC_REQBUFS, &request) < 0)
    throw std::runtime_error("camera " + path_ + " does not stream into mmap buffers: " + errno_text(errno));
  if (request.count < 2)
    throw std::runtime_error("camera " + path_ + " gave " + std::to_string(request.count) +
                             " buffer(s); need 2");
  for (std::uint32_t i = 0; i < request.count; ++i) {
    v4l2_buffer buffer{};
    buffer.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    buffer.memory = V4L2_MEMORY_MMAP;
    buffer.index = i;
    if (device_->ioctl(fd_, VIDIOC_QUERYBUF, &buffer) < 0)
      throw std::runtime_error("camera " + path_ + ": VIDIOC_QUERYBUF failed: " + errno_text(errno));
    void* start = device_->mmap(buffer.length, PROT_READ | PROT_WRITE, MAP_SHARED, fd_, buffer.m.offset);
    if (start == MAP_FAILED)
      throw std::runtime_error("camera " + path_ + ": cannot map buffer " + std::to_string(i) + ": " +
                               errno_text(errno));
    buffers_.push_back({start, buffer.length});
    if (device_->ioctl(fd_, VIDIOC_QBUF, &buffer) < 0)
      throw std::runtime_error("camera " + path_ + ": VIDIOC_QBUF failed: " + errno_text(errno));
  }
  int type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  if (device_->ioctl(fd_, VIDIOC_STREAMON, &type) < 0)
    throw std::runtime_error("camera " + path_ + " cannot start streaming: " + errno_text(errno));
  streaming_ = true;
}

void V4l2CameraSource::release() {
  if (fd_ < 0) return;
  // After a device loss these calls fail with ENODEV; the point is to free what is ours.
  if (streaming_) {
    int type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    device_->ioctl(fd_, VIDIOC_STREAMOFF, &type);
    streaming_ = false;
  }
  for (const Buffer& buffer : buffers_) device_->munmap(buffer.start, buffer.length);
  if (!buffers_.empty()) {
    v4l2_requestbuffers none{};
    none.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    none.memory = V4L2_MEMORY_MMAP;
    device_->ioctl(fd_, VIDIOC_REQBUFS, &none);
  }
  buffers_.clear();
  device_->close(fd_);
  fd_ = -1;
}

std::optional<Frame> V4l2CameraSource::lose(const std::string& what, int error) {
  std::string message;
  if (error == 0) {
    char seconds[32];
    std::snprintf(seconds, sizeof seconds, "%.1f", request_.timeout_ms / 1000.0);
    message = "camera " + info_.name + " delivered no frame for " + seconds + " s; stream ended";
  } else if (error == ENODEV || error == ENXIO || error == ENOENT) {
    message = "camera " + info_.name + " was disconnected (" + what + ": " + errno_text(error) + ")";
  } else {
    message = "camera " + info_.name + " stopped with an error (" + what + ": " + errno_text(error) + ")";
  }
  release();
  end_ = {StreamEnd::device_lost, message};
  return std::nullopt;
}

bool V4l2CameraSource::decode(const Buffer& buffer, std::size_t bytes, cv::Mat& out) {
  bytes = std::min(bytes, buffer.length);
  const auto* data = static_cast<const std::uint8_t*>(buffer.start);
  if (is_jpeg(format_.fourcc)) {
    try {
      out = jpeg_->decode(data, bytes, request_.fit);
    } catch (const std::runtime_error&) {
      return false;  // a bad or cut JPEG from the camera: a counted drop
    }
    return true;
  }
  int bytes_per_pixel = format_.fourcc == V4L2_PIX_FMT_YUYV ? 2 : 3;
  std::size_t needed = static_cast<std::size_t>(bytes_per_line_) * (format_.height - 1) +
                       static_cast<std::size_t>(format_.width) * bytes_per_pixel;
  if (bytes < needed) return false;  // a short frame: the camera sent less than one image
  if (format_.fourcc == V4L2_PIX_FMT_YUYV) {
    out = yuyv_to_bgr(data, {format_.width, format_.height}, static_cast<std::size_t>(bytes_per_line_),
                      request_.fit);
    return true;
  }
  cv::Mat image(format_.height, format_.width, CV_8UC3, buffer.start,
                static_cast<std::size_t>(bytes_per_line_));
  if (format_.fourcc == V4L2_PIX_FMT_RGB24)
    cv::cvtColor(image, out, cv::COLOR_RGB2BGR);
  else
    out = image.clone();
  out = shrink_to_fit(out, request_.fit);
  return true;
}

std::optional<Frame> V4l2CameraSource::next() {
  if (fd_ < 0) {
    if (end_.reason != StreamEnd::none) return std::nullopt;
    throw std::runtime_error("camera source is not open: " + path_);
  }
  if (lost_after_this_frame_) return lose("VIDIOC_QBUF", lost_error_);
  constexpr int slice_ms = 50;  // poll in slices so interrupt() is seen quickly
  auto deadline = CaptureClock::now() + std::chrono::milliseconds(request_.timeout_ms);
  while (true) {
    if (interrupted_) {
      end_ = {StreamEnd::interrupted, "interrupted: " + info_.name};
      return std::nullopt;
    }
    auto now = CaptureClock::now();
    if (now >= deadline) return lose("poll", 0);
    int wait_ms = static_cast<int>(std::min<long>(
        slice_ms, std::chrono::duration_cast<std::chrono::milliseconds>(deadline - now).count() + 1));
    int events = device_->poll(fd_, wait_ms);
    if (events < 0) {
      if (errno == EINTR) continue;
      return lose("poll", errno);
    }
    if (events == 0) continue;
    if (events & POLLNVAL) return lose("poll", EBADF);

    v4l2_buffer buffer{};
    buffer.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    buffer.memory = V4L2_MEMORY_MMAP;
    if (device_->ioctl(fd_, VIDIOC_DQBUF, &buffer) < 0) {
      if (errno == EAGAIN) {
        // POLLERR without a buffer: do not spin at full speed until the deadline.
        if (events & (POLLERR | POLLHUP)) std::this_thread::sleep_for(std::chrono::milliseconds(5));
        continue;
      }
      return lose("VIDIOC_DQBUF", errno);
    }
    bool good =
        buffer.index < buffers_.size() && !(buffer.flags & V4L2_BUF_FLAG_ERROR) && buffer.bytesused > 0;
    cv::Mat image;
    if (good) good = decode(buffers_[buffer.index], buffer.bytesused, image);
    // The pixels are copied out: hand the buffer straight back so the driver always has one to fill.
    if (device_->ioctl(fd_, VIDIOC_QBUF, &buffer) < 0) {
      if (!good) return lose("VIDIOC_QBUF", errno);
      lost_after_this_frame_ = true;  // deliver this frame, end on the next call
      lost_error_ = errno;
    }
    if (!good) {
      ++corrupt_frames_;
      deadline = CaptureClock::now() + std::chrono::milliseconds(request_.timeout_ms);  // it is alive
      continue;
    }
    Frame frame;
    frame.image = std::move(image);
    frame.index = delivered_++;
    frame.arrival = CaptureClock::now();
    bool monotonic = (buffer.flags & V4L2_BUF_FLAG_TIMESTAMP_MASK) == V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC;
    if (monotonic && (buffer.timestamp.tv_sec != 0 || buffer.timestamp.tv_usec != 0))
      frame.timestamp_s = static_cast<double>(buffer.timestamp.tv_sec) + buffer.timestamp.tv_usec * 1e-6;
    else
      frame.timestamp_s = std::chrono::duration<double>(frame.arrival.time_since_epoch()).count();
    return frame;
  }
}

void V4l2CameraSource::close() { release(); }

bool V4l2CameraSource::is_open() const { return fd_ >= 0; }

SourceInfo V4l2CameraSource::info() const { return info_; }

EndOfStream V4l2CameraSource::end() const { return end_; }

void V4l2CameraSource::interrupt() { interrupted_ = true; }

}  // namespace toonface
