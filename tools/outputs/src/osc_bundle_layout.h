#pragma once
// OSC 1.0 bundles laid out once and sent again with new numbers: VmcSender's encoder, so that a frame
// costs no allocation and no encoding beyond writing its numbers. Private to toonface_outputs.
#include <cstddef>
#include <cstdint>
#include <initializer_list>
#include <string_view>
#include <vector>

namespace toonface::osc {

/// \brief The datagrams of a fixed sequence of OSC messages.
///
/// Represents: messages in the order added, packed greedily into bundles (timetag "immediately") of at
/// most max_bytes each: a bundle takes messages until the next would pass max_bytes (a message too big
/// for any bundle goes alone into one). Each number argument ('i' or 'f') is a slot, numbered from 0 in
/// the order added; string arguments are fixed by add().
/// Ensures: datagrams() is well-formed OSC 1.0 (sizes multiples of 4, strings NUL-padded, big-endian
/// numbers) whatever the slots hold.
class BundleLayout {
 public:
  /// \throw std::invalid_argument if max_bytes < 64.
  explicit BundleLayout(std::size_t max_bytes);

  /// \brief Appends a message to \p address whose arguments have the type tags \p tags (each 's', 'i'
  /// or 'f'), its strings taken from \p strings in order, its numbers 0 until set. Returns the slot of
  /// its first number (slot_count() before the call).
  /// \throw std::invalid_argument for another tag, an address not starting with '/', a string holding
  /// a NUL, or a string count other than the 's' tags'.
  std::size_t add(std::string_view address, std::string_view tags,
                  std::initializer_list<std::string_view> strings = {});

  /// \brief Writes a number into its slot. \pre slot < slot_count() and the slot's tag is 'f' / 'i'.
  void set_float(std::size_t slot, float value);
  void set_int(std::size_t slot, std::int32_t value);

  std::size_t slot_count() const { return slots_.size(); }
  const std::vector<std::vector<std::uint8_t>>& datagrams() const { return datagrams_; }

 private:
  struct Slot {
    std::uint32_t datagram;
    std::uint32_t offset;
  };
  void write32(std::size_t slot, std::uint32_t bits);

  std::size_t max_bytes_;
  std::vector<std::vector<std::uint8_t>> datagrams_;
  std::vector<Slot> slots_;
};

}  // namespace toonface::osc
