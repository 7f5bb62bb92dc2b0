#include "outputs/vmc_sender.h"

#include "osc_bundle_layout.h"

#include <arpa/inet.h>
#include <netdb.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <vector>

namespace toonface {

namespace {

std::string resolve_ipv4(const std::string& host) {
  addrinfo hints{};
  hints.ai_family = AF_INET;
  hints.ai_socktype = SOCK_DGRAM;
  addrinfo* found = nullptr;
  const int e = ::getaddrinfo(host.c_str(), nullptr, &hints, &found);
  if (e != 0 || !found)
    throw std::invalid_argument("VMC host '" + host +
                                "' does not resolve to an IPv4 address: " + ::gai_strerror(e));
  char text[INET_ADDRSTRLEN] = {};
  const auto* in = reinterpret_cast<const sockaddr_in*>(found->ai_addr);
  ::inet_ntop(AF_INET, &in->sin_addr, text, sizeof(text));
  ::freeaddrinfo(found);
  return text;
}

void check_options(const VmcSenderOptions& o) {
  if (o.max_packet_bytes < 256 || o.max_packet_bytes > 65507)
    throw std::invalid_argument("VMC max packet size " + std::to_string(o.max_packet_bytes) +
                                " is not in 256-65507 bytes");
  if (!(o.neck_share >= 0.0 && o.neck_share <= 1.0))
    throw std::invalid_argument("VMC neck share " + std::to_string(o.neck_share) + " is not in [0, 1]");
  for (double v : {o.neck_position[0], o.neck_position[1], o.neck_position[2], o.head_position[0],
                   o.head_position[1], o.head_position[2]})
    if (!std::isfinite(v)) throw std::invalid_argument("VMC bone rest position is not finite");
}

}  // namespace

// The frame's numbers, in the layout's slots (see VmcSender's contract for the messages).
struct Slots {
  std::size_t status = 0, time = 0, neck = 0, head = 0, arkit = 0, vrm = 0;
};

struct VmcSender::Impl {
  int fd = -1;
  sockaddr_in to{};
  std::string ip;
  int port = 0;
  VmcSenderOptions options;
  VmcSenderStats stats;
  osc::BundleLayout layout{1500};
  Slots slots;

  ~Impl() {
    if (fd >= 0) ::close(fd);
  }

  double finite(double v) {
    if (std::isfinite(v)) return v;
    ++stats.sanitised;
    return 0.0;
  }

  // Lays the frame's messages out once; a frame then only writes its numbers.
  void lay_out() {
    const VmcSenderOptions& o = options;
    layout = osc::BundleLayout(static_cast<std::size_t>(o.max_packet_bytes));
    const std::size_t ok = layout.add("/VMC/Ext/OK", "iiii");
    layout.set_int(ok, 1);      // loaded
    layout.set_int(ok + 1, 3);  // calibrated
    layout.set_int(ok + 2, 0);  // normal mode
    slots.status = ok + 3;
    slots.time = layout.add("/VMC/Ext/T", "f");
    const std::size_t root = layout.add("/VMC/Ext/Root/Pos", "sfffffff", {"root"});
    layout.set_float(root + 6, 1.f);  // at rest: the identity quaternion's w
    slots.neck = layout.add("/VMC/Ext/Bone/Pos", "sfffffff", {"Neck"});
    slots.head = layout.add("/VMC/Ext/Bone/Pos", "sfffffff", {"Head"});
    for (int k = 0; k < 3; ++k) {
      layout.set_float(slots.neck + k, static_cast<float>(o.neck_position[size_t(k)]));
      layout.set_float(slots.head + k, static_cast<float>(o.head_position[size_t(k)]));
    }
    slots.arkit = slots.vrm = layout.slot_count();
    if (o.names != VmcNames::vrm)
      for (const std::string& name : perfect_sync_names()) layout.add("/VMC/Ext/Blend/Val", "sf", {name});
    slots.vrm = layout.slot_count();
    if (o.names != VmcNames::arkit)
      for (const std::string& name : vrm_preset_names()) layout.add("/VMC/Ext/Blend/Val", "sf", {name});
    layout.add("/VMC/Ext/Blend/Apply", "");
  }

  void set_rotation(std::size_t bone, const UnityQuaternion& q) {
    const double v[4] = {q.x, q.y, q.z, q.w};
    for (int k = 0; k < 4; ++k) layout.set_float(bone + 3 + size_t(k), static_cast<float>(v[k]));
  }

  bool send(const std::vector<std::uint8_t>& datagram) {
    // Never blocks the frame loop: a full socket buffer is a counted error, like any other.
    const ssize_t sent = ::sendto(fd, datagram.data(), datagram.size(), MSG_DONTWAIT | MSG_NOSIGNAL,
                                  reinterpret_cast<const sockaddr*>(&to), sizeof(to));
    if (sent == static_cast<ssize_t>(datagram.size())) {
      ++stats.packets;
      stats.bytes += datagram.size();
      return true;
    }
    ++stats.send_errors;
    stats.last_error = "VMC send to " + ip + ":" + std::to_string(port) +
                       " failed: " + (sent < 0 ? std::string(std::strerror(errno)) : "short send");
    return false;
  }
};

VmcSender::VmcSender(const std::string& host, int port, VmcSenderOptions options)
    : impl_(std::make_unique<Impl>()) {
  if (port < 1 || port > 65535)
    throw std::invalid_argument("VMC port " + std::to_string(port) + " is not in 1-65535");
  check_options(options);
  Impl& s = *impl_;
  s.ip = resolve_ipv4(host);
  s.port = port;
  s.options = options;
  s.to.sin_family = AF_INET;
  s.to.sin_port = htons(static_cast<std::uint16_t>(port));
  ::inet_pton(AF_INET, s.ip.c_str(), &s.to.sin_addr);
  // Unconnected: a receiver that is not up yet (ICMP port unreachable) is not an error of later sends.
  s.fd = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (s.fd < 0)
    throw std::runtime_error(std::string("VMC: cannot open a UDP socket: ") + std::strerror(errno));
  s.lay_out();
}

VmcSender::~VmcSender() = default;
VmcSender::VmcSender(VmcSender&&) noexcept = default;
VmcSender& VmcSender::operator=(VmcSender&&) noexcept = default;

bool VmcSender::send(const VmcFrame& frame) {
  Impl& s = *impl_;
  ++s.stats.frames;
  s.layout.set_int(s.slots.status, frame.tracked ? 1 : 0);
  s.layout.set_float(s.slots.time, static_cast<float>(s.finite(frame.time)));
  const UnityQuaternion q =
      unity_from_head_rotation(s.finite(frame.yaw), s.finite(frame.pitch), s.finite(frame.roll));
  s.set_rotation(s.slots.neck, fraction(q, s.options.neck_share));
  s.set_rotation(s.slots.head, fraction(q, 1.0 - s.options.neck_share));

  ArkitWeights w = frame.weights;
  for (double& v : w) v = std::clamp(s.finite(v), 0.0, 1.0);
  // Each Blend/Val message has one number: its slot follows the last one's.
  if (s.options.names != VmcNames::vrm)
    for (int i = 0; i < kArkitCount; ++i)
      s.layout.set_float(s.slots.arkit + size_t(i), static_cast<float>(w[size_t(i)]));
  if (s.options.names != VmcNames::arkit) {
    const VrmWeights v = vrm_from_arkit(w);
    for (int i = 0; i < kVrmPresetCount; ++i)
      s.layout.set_float(s.slots.vrm + size_t(i), static_cast<float>(v[size_t(i)]));
  }
  bool all_sent = true;
  for (const std::vector<std::uint8_t>& datagram : s.layout.datagrams())
    all_sent = s.send(datagram) && all_sent;
  return all_sent;
}

const VmcSenderStats& VmcSender::stats() const { return impl_->stats; }
const VmcSenderOptions& VmcSender::options() const { return impl_->options; }
const std::string& VmcSender::address() const { return impl_->ip; }
int VmcSender::port() const { return impl_->port; }

}  // namespace toonface
