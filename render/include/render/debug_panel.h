#pragma once
/// \file debug_panel.h
/// \brief A Dear ImGui panel over a GlWindow for `toonface live`: the weights filter and gain settings
/// as sliders and the current weights as bars. ImGui stays inside render/: callers fill and read plain
/// data (a settings struct, names and values).
///
/// \code
///   GlWindow window;
///   DebugPanel panel(window);
///   PanelSettings settings;
///   while (window.poll()) {
///     window.show(frame);
///     panel.draw(settings, names, values);  // after show(), before swap_buffers()
///     window.swap_buffers();
///   }
/// \endcode

#include <render/gl_context.h>

#include <memory>
#include <string>
#include <vector>

namespace toonface {

/// \brief What the panel edits: the live weights filter (One Euro) and a global expression gain.
struct PanelSettings {
  bool filter_on = false;   ///< One Euro filter on the weights (off: as `toonface replay`)
  float min_cutoff = 0.5f;  ///< Hz, the filter's cutoff at rest
  float beta = 2.0f;        ///< the filter's cutoff increase per unit of speed
  float gain = 1.0f;        ///< every weight is multiplied by this (then clamped to [0, 1])
  bool overlay = true;      ///< shown in the panel (the overlay key toggles it)
};

/// \brief Slider ranges of the panel (also what callers may clamp to).
namespace panel_limits {
constexpr float min_cutoff_lo = 0.01f, min_cutoff_hi = 10.0f;
constexpr float beta_lo = 0.0f, beta_hi = 20.0f;
constexpr float gain_lo = 0.0f, gain_hi = 3.0f;
}  // namespace panel_limits

/// \brief A Dear ImGui panel drawn into a GlWindow.
///
/// Represents: ImGui's context and its GLFW / OpenGL 3 back ends for one window (one panel per
/// process). Requires: \p window outlives it; used from the window's thread. Ensures: draw() leaves the
/// window's key callback working (ImGui chains to it).
class DebugPanel {
 public:
  /// \brief Sets up ImGui on \p window. \throw std::runtime_error if a back end does not initialise.
  explicit DebugPanel(GlWindow& window);
  ~DebugPanel();
  DebugPanel(const DebugPanel&) = delete;
  DebugPanel& operator=(const DebugPanel&) = delete;

  bool visible() const { return visible_; }
  void set_visible(bool visible) { visible_ = visible; }
  void toggle() { visible_ = !visible_; }

  /// \brief Draws the panel (when visible) into the window's back buffer: \p settings as widgets (edited
  /// in place), \p names / \p values (same length, values in [0, 1]) as bars, \p status as text lines.
  /// Call after GlWindow::show() and before swap_buffers().
  /// \return true if the user changed \p settings in this frame.
  /// \throw std::invalid_argument if \p names and \p values differ in length.
  bool draw(PanelSettings& settings, const std::vector<std::string>& names, const std::vector<float>& values,
            const std::vector<std::string>& status = {});

 private:
  GlWindow& window_;
  bool visible_ = true;
};

}  // namespace toonface
