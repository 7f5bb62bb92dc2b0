#pragma once
// YUYV (YUV 4:2:2, the uncompressed format of USB webcams) to BGR8, at full size or shrunk by an integer
// factor in the same pass, so that a small frame never goes through a full-size BGR image.
#include <opencv2/core.hpp>

#include <cstddef>
#include <cstdint>

namespace toonface {

/// \brief The smallest integer factor k >= 1 such that (width / k) x (height / k) (rounded down) fits
/// inside \p fit (0 in a side of \p fit: that side unbounded; 0x0: 1).
/// \throw std::invalid_argument for an empty \p source or a negative \p fit.
int yuyv_shrink_factor(cv::Size source, cv::Size fit);

/// \brief The size yuyv_to_bgr gives: \p source / yuyv_shrink_factor(source, fit), rounded down.
cv::Size yuyv_output_size(cv::Size source, cv::Size fit);

/// \brief Converts one YUYV image to BGR8, shrunk by k = yuyv_shrink_factor(size, fit).
///
/// Requires: size.width even and >= 2, size.height >= 1; \p data holds at least
/// bytes_per_line * (height - 1) + 2 * width bytes; bytes_per_line >= 2 * width.
/// Ensures: an owned CV_8UC3 image of yuyv_output_size(size, fit). With k == 1 it is exactly
/// cv::cvtColor(COLOR_YUV2BGR_YUYV); with k > 1 each output pixel is one k x k block: the mean of its
/// k*k Y samples and of the U and V samples of its pixels, then OpenCV's BT.601 limited-range
/// conversion (its coefficients, to within 1 of its rounding; on average within 1-2 of 255 of
/// cvtColor + cv::resize(INTER_AREA), which converts before averaging); for an even k > 2 the 2x2
/// blocks are converted and then averaged (k/2 x k/2) with cv::INTER_AREA. The last width % k columns and
/// height % k rows are left out. \throw std::invalid_argument if the requirements on size and bytes_per_line
/// do not hold.
cv::Mat yuyv_to_bgr(const std::uint8_t* data, cv::Size size, std::size_t bytes_per_line, cv::Size fit = {});

}  // namespace toonface
