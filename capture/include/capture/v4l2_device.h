#pragma once
// The system calls a V4L2 camera needs, behind one small interface, so tests can inject a fake device
// (this machine has no /dev/video*) and the camera code never calls the kernel directly.
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace toonface {

/// \brief The device layer of a V4L2 camera: the calls of libv4l2 (v4l2_open, v4l2_ioctl, ...) plus
/// poll and listing the device nodes.
///
/// Represents: access to video device nodes. Each call mirrors its POSIX/libv4l2 counterpart: it
/// returns -1 (MAP_FAILED for mmap) and sets errno on failure, so errors such as ENODEV or EIO reach
/// the camera code unchanged.
class V4l2Device {
 public:
  virtual ~V4l2Device() = default;

  /// \brief The video device nodes present ("/dev/video0", ...), in numeric order.
  virtual std::vector<std::string> list_nodes() = 0;
  /// \brief Opens a node; \return a descriptor or -1 with errno set.
  virtual int open(const std::string& path, int flags) = 0;
  virtual int close(int fd) = 0;
  /// \brief A VIDIOC_* request; \return -1 with errno set on failure (EINTR is retried inside).
  virtual int ioctl(int fd, unsigned long request, void* arg) = 0;
  /// \brief Maps a driver buffer; \return the address or MAP_FAILED with errno set.
  virtual void* mmap(std::size_t length, int prot, int flags, int fd, std::int64_t offset) = 0;
  virtual int munmap(void* address, std::size_t length) = 0;
  /// \brief Waits up to \p timeout_ms for \p fd to become readable.
  /// \return the poll revents (POLLIN, POLLERR, ...), 0 on timeout, -1 with errno on failure.
  virtual int poll(int fd, int timeout_ms) = 0;
};

/// \brief The real device layer: libv4l2 (which also converts formats some cameras cannot give).
std::shared_ptr<V4l2Device> make_system_v4l2_device();

}  // namespace toonface
