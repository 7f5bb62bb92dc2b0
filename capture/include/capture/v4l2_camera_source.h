#pragma once
// A V4L2 webcam as a FrameSource, plus listing the cameras and choosing a capture format.
#include "capture/frame_source.h"
#include "capture/v4l2_device.h"

#include <atomic>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace toonface {

class JpegDecoder;

/// One frame size a pixel format offers, with the rates the driver lists for it.
struct CameraFrameSize {
  int width = 0;
  int height = 0;
  /// Frame rates listed (discrete intervals), or {min, max} if fps_range; empty when unknown.
  std::vector<double> fps;
  bool fps_range = false;
};

/// One pixel format a camera offers.
struct CameraPixelFormat {
  std::uint32_t fourcc = 0;
  std::string description;  ///< the driver's words, e.g. "Motion-JPEG"
  bool emulated = false;    ///< converted by libv4l2, not native to the camera
  /// Discrete sizes; for a stepwise/continuous format, its smallest and largest size with stepwise.
  std::vector<CameraFrameSize> sizes;
  bool stepwise = false;
};

/// A video capture device found on the machine.
struct CameraInfo {
  std::string path;    ///< "/dev/video0"
  std::string name;    ///< the card name, e.g. "HD Webcam C525"
  std::string driver;  ///< e.g. "uvcvideo"
  std::string bus;     ///< e.g. "usb-0000:00:14.0-1"
  std::vector<CameraPixelFormat> formats;
};

/// What the caller would like from a camera.
struct CameraRequest {
  int width = 640;
  int height = 480;
  double fps = 30.0;
  int buffers = 3;        ///< driver buffers: few keep latency low (2-3); at least 2
  int timeout_ms = 2000;  ///< a camera silent this long is treated as lost
  /// Frames handed out fit inside this size (0x0: the capture size). The camera still captures at
  /// width x height; MJPEG frames are decoded at the largest DCT scale that fits (JpegDecoder), YUYV
  /// frames converted shrunk by the integer factor that fits (yuyv_to_bgr), others shrunk with
  /// cv::INTER_AREA to fit_size.
  cv::Size fit{};
};

/// The format to ask the driver for.
struct CameraFormat {
  std::uint32_t fourcc = 0;
  int width = 0;
  int height = 0;
  double fps = 0.0;  ///< 0 when the driver lists no rates (keep its default)
};

/// \brief "MJPG", "YUYV", ... for a V4L2 fourcc.
std::string fourcc_to_string(std::uint32_t fourcc);

/// \brief True for the pixel formats this source decodes: MJPEG, YUYV, and (as a last resort, usually
/// emulated by libv4l2) BGR24/RGB24.
bool is_decodable_format(std::uint32_t fourcc);

/// \brief Every video capture device: name, driver, formats, sizes and rates (VIDIOC_QUERYCAP,
/// VIDIOC_ENUM_FMT, VIDIOC_ENUM_FRAMESIZES, VIDIOC_ENUM_FRAMEINTERVALS). Nodes that are not capture
/// devices (UVC metadata nodes) or cannot be opened (busy, no permission) are left out.
/// \return an empty list when there is no camera (not an error).
std::vector<CameraInfo> list_cameras(V4l2Device& device);

/// \brief A few lines for a user: path, name, driver, bus, then one line per pixel format with its
/// sizes and rates, e.g. "  MJPG  Motion-JPEG: 640x480 @ 30/15 fps, 1280x720 @ 30 fps".
std::string describe_camera(const CameraInfo& camera);

/// \brief The camera at \p path, or the first camera when \p path is empty.
/// \throw std::runtime_error saying there is no camera at all, or that \p path is not one of the
/// cameras found (and listing them).
CameraInfo find_camera(V4l2Device& device, const std::string& path = "");

/// \brief Chooses the format to ask for: the size nearest the request (exact first), then a listed
/// rate reaching the requested one, then MJPEG before YUYV (MJPEG reaches full rate at large sizes
/// over USB) before emulated formats.
/// \throw std::runtime_error if the camera offers no format this source can decode.
CameraFormat choose_camera_format(const CameraInfo& camera, const CameraRequest& request);

/// \brief Frames from a V4L2 camera.
///
/// Represents: one open camera streaming into a few mmap'ed driver buffers.
/// Requires: \p device outlives the source.
/// Ensures: open() negotiates a format with choose_camera_format and the driver (which may adjust it:
/// format() tells what was agreed); frames are BGR8 with timestamp_s = the driver's timestamp
/// (CLOCK_MONOTONIC seconds, the same clock as CaptureClock) or the arrival time when the driver gives
/// none; frames fit inside request.fit (info().size says their size, info().native_size the capture
/// size); a corrupt frame (a JPEG that does not decode or is cut, error flag, short buffer) is skipped
/// and counted; a camera that disappears
/// (ENODEV, EIO) or stays silent for timeout_ms ends the stream with StreamEnd::device_lost and a
/// message, releases the device, and can be re-opened with open(); next() never blocks longer than
/// timeout_ms.
class V4l2CameraSource : public FrameSource {
 public:
  V4l2CameraSource(std::shared_ptr<V4l2Device> device, std::string path, CameraRequest request = {});
  ~V4l2CameraSource() override;

  /// \throw std::runtime_error naming the camera: absent, busy, not a capture device, no decodable
  /// format, streaming or buffer setup refused; std::invalid_argument for fewer than 2 buffers, a
  /// timeout <= 0 or a negative fit.
  void open() override;
  std::optional<Frame> next() override;
  void close() override;
  bool is_open() const override;
  SourceInfo info() const override;
  EndOfStream end() const override;
  void interrupt() override;

  /// The format agreed with the driver (after open()).
  const CameraFormat& format() const { return format_; }
  /// Number of driver buffers in use (after open()).
  int buffer_count() const { return static_cast<int>(buffers_.size()); }
  /// Frames skipped because they were corrupt, since open().
  long corrupt_frames() const { return corrupt_frames_; }

 private:
  struct Buffer {
    void* start = nullptr;
    std::size_t length = 0;
  };
  void setup_buffers();
  void release();
  std::optional<Frame> lose(const std::string& what, int error);
  bool decode(const Buffer& buffer, std::size_t bytes, cv::Mat& out);

  std::shared_ptr<V4l2Device> device_;
  std::string path_;
  CameraRequest request_;
  CameraFormat format_;
  int bytes_per_line_ = 0;
  int fd_ = -1;
  bool streaming_ = false;
  std::vector<Buffer> buffers_;
  std::unique_ptr<JpegDecoder> jpeg_;  // MJPEG formats only
  SourceInfo info_;
  EndOfStream end_;
  long delivered_ = 0;
  long corrupt_frames_ = 0;
  bool lost_after_this_frame_ = false;
  int lost_error_ = 0;
  std::atomic<bool> interrupted_{false};
};

}  // namespace toonface
