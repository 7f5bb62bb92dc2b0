#pragma once
// The size a frame is shrunk to so that it fits a bound, keeping its aspect; and shrinking to it.
#include <opencv2/core.hpp>

namespace toonface {

/// \brief The largest size with \p source's aspect that fits inside \p fit (width <= fit.width and
/// height <= fit.height); \p source itself when it already fits (never enlarges).
///
/// Requires: source non-empty; fit.width, fit.height >= 0, where 0 leaves that dimension unbounded
/// (so {0, 0} means "full size").
/// Ensures: each side >= 1; the aspect is kept to rounding (each side is rounded to nearest, then
/// clamped to the bound).
/// \throw std::invalid_argument if a side of \p fit is negative or \p source is empty.
cv::Size fit_size(cv::Size source, cv::Size fit);

/// \brief True when \p fit bounds nothing ({0, 0}).
inline bool is_full_size(cv::Size fit) { return fit.width == 0 && fit.height == 0; }

/// \brief \p image shrunk with cv::INTER_AREA to fit_size(image.size(), fit), or \p image itself (not
/// a copy) when it already fits.
cv::Mat shrink_to_fit(const cv::Mat& image, cv::Size fit);

}  // namespace toonface
