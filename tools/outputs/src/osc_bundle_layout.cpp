#include "osc_bundle_layout.h"

#include <cstring>
#include <stdexcept>
#include <string>

namespace toonface::osc {

namespace {

constexpr std::size_t kBundleHeader = 16;  // "#bundle\0" and the timetag
constexpr std::uint8_t kImmediately[8] = {0, 0, 0, 0, 0, 0, 0, 1};

void put32(std::uint8_t* p, std::uint32_t v) {
  p[0] = std::uint8_t(v >> 24), p[1] = std::uint8_t(v >> 16), p[2] = std::uint8_t(v >> 8),
  p[3] = std::uint8_t(v);
}

// An OSC string: the text, a NUL, then NULs up to a multiple of 4.
void append_string(std::vector<std::uint8_t>& out, std::string_view s) {
  if (s.find('\0') != std::string_view::npos) throw std::invalid_argument("OSC string holds a NUL");
  out.insert(out.end(), s.begin(), s.end());
  out.resize(out.size() + 4 - s.size() % 4, 0);
}

}  // namespace

BundleLayout::BundleLayout(std::size_t max_bytes) : max_bytes_(max_bytes) {
  if (max_bytes < 64) throw std::invalid_argument("OSC bundle limit " + std::to_string(max_bytes) + " < 64");
}

std::size_t BundleLayout::add(std::string_view address, std::string_view tags,
                              std::initializer_list<std::string_view> strings) {
  if (address.empty() || address[0] != '/')
    throw std::invalid_argument("OSC address '" + std::string(address) + "' does not start with '/'");
  std::vector<std::uint8_t> m;
  append_string(m, address);
  std::string type_tags(1, ',');
  type_tags += tags;
  append_string(m, type_tags);
  std::vector<std::size_t> numbers;  // offsets of the number arguments in m
  const std::string_view* text = strings.begin();
  for (char tag : tags) {
    if (tag == 's') {
      if (text == strings.end()) throw std::invalid_argument("OSC message has fewer strings than 's' tags");
      append_string(m, *text++);
    } else if (tag == 'i' || tag == 'f') {
      numbers.push_back(m.size());
      m.resize(m.size() + 4, 0);
    } else {
      throw std::invalid_argument(std::string("OSC type tag '") + tag + "' is not s, i or f");
    }
  }
  if (text != strings.end()) throw std::invalid_argument("OSC message has more strings than 's' tags");

  const bool full = !datagrams_.empty() && datagrams_.back().size() > kBundleHeader &&
                    datagrams_.back().size() + 4 + m.size() > max_bytes_;
  if (datagrams_.empty() || full) {
    datagrams_.emplace_back();
    std::vector<std::uint8_t>& b = datagrams_.back();
    b.reserve(max_bytes_);
    const char head[8] = "#bundle";
    b.insert(b.end(), head, head + 8);
    b.insert(b.end(), kImmediately, kImmediately + 8);
  }
  std::vector<std::uint8_t>& b = datagrams_.back();
  const std::size_t at = b.size() + 4;  // the message starts after its element size
  b.resize(at);
  put32(b.data() + at - 4, static_cast<std::uint32_t>(m.size()));
  b.insert(b.end(), m.begin(), m.end());
  const std::size_t first = slots_.size();
  for (std::size_t offset : numbers)
    slots_.push_back(
        {static_cast<std::uint32_t>(datagrams_.size() - 1), static_cast<std::uint32_t>(at + offset)});
  return first;
}

void BundleLayout::write32(std::size_t slot, std::uint32_t bits) {
  const Slot& s = slots_[slot];
  put32(datagrams_[s.datagram].data() + s.offset, bits);
}

void BundleLayout::set_float(std::size_t slot, float value) {
  std::uint32_t bits;
  std::memcpy(&bits, &value, 4);
  write32(slot, bits);
}

void BundleLayout::set_int(std::size_t slot, std::int32_t value) {
  write32(slot, static_cast<std::uint32_t>(value));
}

}  // namespace toonface::osc
