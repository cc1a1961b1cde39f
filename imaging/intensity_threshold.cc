// ITK translation unit (Otsu): includes no core/ header that pulls in Eigen (DESIGN.md §3).
#include "imaging/intensity_threshold.h"

#include <itkImage.h>
#include <itkImageToHistogramFilter.h>
#include <itkOtsuThresholdCalculator.h>

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace brainshift {
namespace {

constexpr int kBins = 256;
// A Gumbel density exp(-(z + e^-z)) (the maximum of many Gaussian samples: a MIP ray
// through tissue) falls to half its mode at z = 1.460 and to 5% at z = 3.977.
constexpr double kGumbelTailPerHalfWidth = 3.977 / 1.460;

// Range of the values; throws on empty, non-finite or constant input.
std::pair<float, float> checked_range(const std::vector<float>& values, const std::string& what) {
  if (values.empty()) throw std::invalid_argument(what + ": no value to threshold");
  float lo = values.front(), hi = values.front();
  for (std::size_t n = 0; n < values.size(); ++n) {
    const float v = values[n];
    if (!std::isfinite(v)) {
      std::ostringstream s;
      s << what << ": value " << n << " is " << v;
      throw std::invalid_argument(s.str());
    }
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  if (!(hi > lo)) {
    std::ostringstream s;
    s << what << ": all " << values.size() << " values equal " << lo << ", no contrast to threshold";
    throw std::invalid_argument(s.str());
  }
  return {lo, hi};
}

}  // namespace

HistogramThreshold second_peak_threshold(const std::vector<float>& values, const std::string& what) {
  const auto [lo, hi] = checked_range(values, what);
  const double width = (static_cast<double>(hi) - lo) / kBins;
  std::vector<double> count(kBins, 0.0);
  for (float v : values) ++count[static_cast<std::size_t>(std::min(kBins - 1, static_cast<int>((v - lo) / width)))];

  const double sigma = 2.0;
  const int reach = static_cast<int>(std::ceil(3 * sigma));
  std::vector<double> kernel(static_cast<std::size_t>(2 * reach + 1));
  double kernel_sum = 0;
  for (int d = -reach; d <= reach; ++d) kernel_sum += kernel[static_cast<std::size_t>(d + reach)] = std::exp(-0.5 * d * d / (sigma * sigma));
  std::vector<double> smooth(kBins, 0.0);
  for (int b = 0; b < kBins; ++b)
    for (int d = -reach; d <= reach; ++d)
      smooth[static_cast<std::size_t>(b)] +=
          kernel[static_cast<std::size_t>(d + reach)] / kernel_sum * count[static_cast<std::size_t>(std::clamp(b + d, 0, kBins - 1))];

  const double significant = 0.01 * static_cast<double>(values.size());
  std::vector<int> peaks;
  for (int b = 0; b < kBins; ++b) {
    const double h = smooth[static_cast<std::size_t>(b)];
    const bool above_left = b == 0 || h > smooth[static_cast<std::size_t>(b - 1)];
    const bool above_right = b == kBins - 1 || h >= smooth[static_cast<std::size_t>(b + 1)];
    if (above_left && above_right && h >= significant) peaks.push_back(b);
  }
  HistogramThreshold result;
  result.peaks_found = static_cast<int>(peaks.size());
  if (peaks.empty()) {  // only possible for a spread without any 1% bin: use the mode
    peaks.push_back(static_cast<int>(std::max_element(smooth.begin(), smooth.end()) - smooth.begin()));
  }
  const int peak = peaks.size() >= 2 ? peaks[1] : peaks[0];
  // The first bin above the peak below a fraction of the peak's count.
  const auto first_below = [&](double fraction) {
    int b = peak;
    while (b + 1 < kBins && smooth[static_cast<std::size_t>(b)] >= fraction * smooth[static_cast<std::size_t>(peak)]) ++b;
    return b;
  };
  const int half_width_bins = first_below(0.5) - peak;
  const int b = std::min({first_below(0.05), peak + static_cast<int>(std::ceil(kGumbelTailPerHalfWidth * half_width_bins)),
                          kBins - 1});
  result.peak = static_cast<float>(lo + (peak + 0.5) * width);
  result.threshold = static_cast<float>(lo + (b + 0.5) * width);
  return result;
}

float otsu_threshold(const std::vector<float>& values, const std::string& what) {
  checked_range(values, what);
  using Image = itk::Image<float, 1>;
  auto image = Image::New();
  Image::SizeType size;
  size[0] = values.size();
  image->SetRegions(Image::RegionType(size));
  image->Allocate();
  std::copy(values.begin(), values.end(), image->GetBufferPointer());

  using HistogramFilter = itk::Statistics::ImageToHistogramFilter<Image>;
  auto histogram = HistogramFilter::New();
  histogram->SetInput(image);
  HistogramFilter::HistogramSizeType bins(1);
  bins[0] = kBins;
  histogram->SetHistogramSize(bins);
  histogram->SetAutoMinimumMaximum(true);
  histogram->Update();
  auto otsu = itk::OtsuThresholdCalculator<HistogramFilter::HistogramType, float>::New();
  otsu->SetInput(histogram->GetOutput());
  otsu->Update();
  return otsu->GetThreshold();
}

}  // namespace brainshift
