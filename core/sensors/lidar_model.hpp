#pragma once
// Beam geometry of the Velodyne HDL-32E (the paper's sensor) and VLP-16, in each sensor's firing order.

#include <array>

namespace terrascope::hdl32e {

inline constexpr int kLasers = 32;
inline constexpr double kRotationHz = 10.0;
inline constexpr double kPacketPeriod_s = 552.96e-6;  // 12 firings
inline constexpr int kFiringsPerPacket = 12;
inline constexpr double kFiringPeriod_s = kPacketPeriod_s / kFiringsPerPacket;  // 46.08 µs
inline constexpr double kMinRange_m = 1.0;
inline constexpr double kMaxRange_m = 100.0;

// Vertical angle of each laser (degrees), laser 0 fires first: −30.67° … +10.67°, 1.33° apart,
// interleaved low/high as the sensor fires them.
inline constexpr std::array<double, kLasers> kVerticalAnglesDeg = {
    -30.67, -9.33, -29.33, -8.00, -28.00, -6.67, -26.67, -5.33, -25.33, -4.00, -24.00,
    -2.67,  -22.67, -1.33, -21.33, 0.00,  -20.00, 1.33,  -18.67, 2.67,  -17.33, 4.00,
    -16.00, 5.33,  -14.67, 6.67,  -13.33, 8.00,  -12.00, 9.33,  -10.67, 10.67};

}  // namespace terrascope::hdl32e

namespace terrascope::vlp16 {

// Beam geometry of the Velodyne VLP-16 (Puck): 16 lasers, 2° apart, interleaved low/high.
inline constexpr int kLasers = 16;
inline constexpr double kFiringSequencePeriod_s = 55.296e-6;  // 16 × 2.304 µs + 18.432 µs recharge
inline constexpr double kMinRange_m = 0.5;
inline constexpr double kMaxRange_m = 100.0;

// Vertical angle of each laser id (degrees): −15° … +15°.
inline constexpr std::array<double, kLasers> kVerticalAnglesDeg = {
    -15.0, 1.0, -13.0, 3.0, -11.0, 5.0, -9.0, 7.0, -7.0, 9.0, -5.0, 11.0, -3.0, 13.0, -1.0, 15.0};

}  // namespace terrascope::vlp16
