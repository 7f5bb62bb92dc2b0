#pragma once
/// \file vmc_sender.h
/// \brief Sends face tracking to VTuber apps (VSeeFace, VNyan, Warudo, VMagicMirror, ...) over the VMC
/// protocol: OSC bundles over UDP, as a VMC "Performer" sends them to a "Marionette".

#include "outputs/vmc_blendshapes.h"
#include "outputs/vmc_frame.h"

#include <array>
#include <cstdint>
#include <memory>
#include <string>

namespace toonface {

/// \brief How VmcSender encodes frames.
struct VmcSenderOptions {
  VmcNames names = VmcNames::arkit;  ///< which blendshape names go out (see VmcNames)
  /// The largest UDP payload sent (bytes): a frame's messages are split over as many bundles as needed.
  /// 1500 keeps each datagram within one Ethernet frame's worth; at least 256.
  int max_packet_bytes = 1500;
  /// The share of the head rotation the Neck bone takes (the Head bone takes the rest, so that their
  /// product is the whole rotation), in [0, 1].
  double neck_share = 0.5;
  /// The bones' rest local positions, metres, Unity frame (x right, y up, z forward), relative to the
  /// parent bone (Neck to UpperChest, Head to Neck) of an adult-sized humanoid: receivers that apply
  /// bone positions put the bones there, so zeros would collapse the neck.
  std::array<double, 3> neck_position{0.0, 0.11, -0.01};
  std::array<double, 3> head_position{0.0, 0.09, 0.01};
};

/// \brief What VmcSender has done so far.
struct VmcSenderStats {
  std::uint64_t frames = 0;       ///< send() calls
  std::uint64_t packets = 0;      ///< datagrams sent successfully
  std::uint64_t bytes = 0;        ///< their payload bytes
  std::uint64_t send_errors = 0;  ///< datagrams the socket refused (nobody listening, network down)
  std::uint64_t sanitised = 0;    ///< non-finite inputs replaced by neutral values
  std::string last_error;         ///< the last send error, one line ("" when none)
};

/// \brief A VMC sender: one UDP socket, its target and the frame's datagrams, laid out once (a frame
/// writes its numbers into them: no allocation, no encoding per frame).
///
/// Each send() sends, split over bundles of at most max_packet_bytes (in this order, Apply last):
/// /VMC/Ext/OK 1 3 0 status (loaded, calibrated, normal mode, tracking status 1 tracked / 0 lost),
/// /VMC/Ext/T time, /VMC/Ext/Root/Pos "root" at rest, /VMC/Ext/Bone/Pos "Neck" and "Head" sharing the
/// head rotation (Unity quaternions, see vmc_frame.h), /VMC/Ext/Blend/Val per name (options.names),
/// /VMC/Ext/Blend/Apply.
/// A lost face (frame.tracked false) sends tracking status 0 and otherwise the frame as given: the
/// caller's weights and pose (ExpressionTracker::update_lost() relaxes its weights to neutral over
/// relax_frames and keeps the last pose). The sender adds no smoothing of its own.
/// Requires: nothing of the receiver (UDP: a missing receiver is not an error here, at most a counted
/// send error). Ensures: weights sent in [0, 1] (clamped; NaN sent as 0), unit quaternions, every
/// datagram <= max_packet_bytes; send() never blocks (a full socket buffer is a counted send error); a
/// failed datagram is counted in stats(), never thrown. Not thread-safe.
class VmcSender {
 public:
  /// \brief Targets \p host (a name or IPv4 address, resolved once here) at UDP \p port.
  /// \throw std::invalid_argument for a port outside 1-65535, a host that does not resolve to an IPv4
  /// address, or options out of range (each naming the value); std::runtime_error if no UDP socket
  /// can be opened.
  explicit VmcSender(const std::string& host = "127.0.0.1", int port = 39539, VmcSenderOptions options = {});
  ~VmcSender();
  VmcSender(VmcSender&&) noexcept;
  VmcSender& operator=(VmcSender&&) noexcept;
  VmcSender(const VmcSender&) = delete;
  VmcSender& operator=(const VmcSender&) = delete;

  /// \brief Sends one frame. Returns true when every datagram went out; on false, stats().last_error
  /// says why (the caller reports it; the next send() tries again).
  bool send(const VmcFrame& frame);

  const VmcSenderStats& stats() const;
  const VmcSenderOptions& options() const;
  /// \brief The resolved IPv4 address ("127.0.0.1") and the port.
  const std::string& address() const;
  int port() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace toonface
