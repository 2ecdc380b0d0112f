#include "rosbag_decode.h"

#include <cmath>
#include <cstring>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "strata/error.h"
#include "strata/formats/image_header.h"
#include "strata/formats/limits.h"

namespace strata::drivers {
namespace {

// The decoders copy little-endian wire data straight into host floats and integers.
static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__,
              "ROS1 decoding assumes a little-endian host");

// Reads fields off a serialized message, checking each against the bytes that are left.
class Cursor {
 public:
  Cursor(const std::uint8_t* data, std::size_t size) : p_(data), begin_(data), end_(data + size) {}

  std::uint8_t u8(const char* field) { return take<std::uint8_t>(field); }
  std::uint32_t u32(const char* field) { return take<std::uint32_t>(field); }
  float f32(const char* field) { return take<float>(field); }
  double f64(const char* field) { return take<double>(field); }
  Time time(const char* field) {
    const std::uint32_t sec = u32(field);
    const std::uint32_t nsec = u32(field);
    return static_cast<Time>(sec) * kNanosPerSecond + static_cast<Time>(nsec);
  }
  void string(std::string& out, const char* field) {
    const std::uint32_t n = count(field, 1);
    out.assign(reinterpret_cast<const char*>(p_), n);
    p_ += n;
  }
  void header(Header& out) {
    u32("header.seq");
    out.stamp = time("header.stamp");
    string(out.frame_id, "header.frame_id");
  }
  // An array count, checked so that `count * element_size` bytes really follow.
  std::uint32_t count(const char* field, std::size_t element_size) {
    const std::uint32_t n = u32(field);
    if (static_cast<std::uint64_t>(n) * element_size > left()) {
      throw RosDecodeError("payload too short: field '" + std::string(field) + "' claims " +
                           std::to_string(n) + " elements (" +
                           std::to_string(std::uint64_t{n} * element_size) + " bytes) but only " +
                           std::to_string(left()) + " bytes are left at byte " +
                           std::to_string(offset()) + " of " + std::to_string(total()));
    }
    return n;
  }
  void floats(std::vector<float>& out, const char* field) {
    const std::uint32_t n = count(field, sizeof(float));
    out.resize(n);
    if (n > 0) std::memcpy(out.data(), p_, n * sizeof(float));
    p_ += n * sizeof(float);
  }
  void bytes(std::vector<std::uint8_t>& out, const char* field) {
    const std::uint32_t n = count(field, 1);
    out.assign(p_, p_ + n);
    p_ += n;
  }
  // The start and length of a uint8[] field, without copying it.
  std::pair<const std::uint8_t*, std::size_t> byteSpan(const char* field) {
    const std::uint32_t n = count(field, 1);
    const std::uint8_t* start = p_;
    p_ += n;
    return {start, n};
  }
  void skip(std::size_t n, const char* field) {
    need(n, field);
    p_ += n;
  }
  // The layout is complete: anything left over means the payload is not this type.
  void finish() const {
    if (p_ != end_) {
      throw RosDecodeError("payload is " + std::to_string(total()) + " bytes, " +
                           std::to_string(left()) + " more than its layout (" +
                           std::to_string(offset()) + " bytes)");
    }
  }

 private:
  template <class T>
  T take(const char* field) {
    need(sizeof(T), field);
    T v;
    std::memcpy(&v, p_, sizeof(T));
    p_ += sizeof(T);
    return v;
  }
  void need(std::size_t n, const char* field) const {
    if (n > left()) {
      throw RosDecodeError("payload too short: it ends after " + std::to_string(total()) +
                           " bytes, inside field '" + field + "' (at byte " +
                           std::to_string(offset()) + ", " + std::to_string(n) + " bytes needed)");
    }
  }
  std::size_t left() const { return static_cast<std::size_t>(end_ - p_); }
  std::size_t offset() const { return static_cast<std::size_t>(p_ - begin_); }
  std::size_t total() const { return static_cast<std::size_t>(end_ - begin_); }

  const std::uint8_t* p_;
  const std::uint8_t* begin_;
  const std::uint8_t* end_;
};

}  // namespace

double yawOf(double x, double y, double z, double w) {
  return std::atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z));
}

void decodeLaserScan(const std::uint8_t* data, std::size_t size, msg::LaserScan& out) {
  Cursor c(data, size);
  c.header(out.header);
  out.angle_min = c.f32("angle_min");
  c.f32("angle_max");  // implied by angle_min, angle_increment and the beam count
  out.angle_increment = c.f32("angle_increment");
  out.time_increment = c.f32("time_increment");
  out.scan_time = c.f32("scan_time");
  out.range_min = c.f32("range_min");
  out.range_max = c.f32("range_max");
  c.floats(out.ranges, "ranges");
  c.floats(out.intensities, "intensities");
  if (out.ranges.size() > formats::kMaxBeamsPerScan) {
    throw RosDecodeError("LaserScan has " + std::to_string(out.ranges.size()) +
                         " ranges, over the limit of " +
                         std::to_string(formats::kMaxBeamsPerScan) + " beams per scan");
  }
  c.finish();
}

void decodeOdometry(const std::uint8_t* data, std::size_t size, msg::Odometry& out) {
  Cursor c(data, size);
  c.header(out.header);
  c.string(out.child_frame_id, "child_frame_id");
  const double x = c.f64("pose.pose.position.x");
  const double y = c.f64("pose.pose.position.y");
  c.f64("pose.pose.position.z");
  const double qx = c.f64("pose.pose.orientation.x");
  const double qy = c.f64("pose.pose.orientation.y");
  const double qz = c.f64("pose.pose.orientation.z");
  const double qw = c.f64("pose.pose.orientation.w");
  c.skip(36 * sizeof(double), "pose.covariance");
  out.vx = c.f64("twist.twist.linear.x");
  out.vy = c.f64("twist.twist.linear.y");
  c.skip(3 * sizeof(double), "twist.twist.linear.z, angular.x, angular.y");
  out.wz = c.f64("twist.twist.angular.z");
  c.skip(36 * sizeof(double), "twist.covariance");
  c.finish();
  out.pose = {x, y, yawOf(qx, qy, qz, qw)};
}

void decodeTfMessage(const std::uint8_t* data, std::size_t size, std::vector<RosTransform>& out) {
  Cursor c(data, size);
  // Smallest TransformStamped: seq, stamp, two empty strings, 7 float64.
  constexpr std::size_t kMinTransform = 4 + 8 + 4 + 4 + 7 * 8;
  const std::uint32_t n = c.count("transforms", kMinTransform);
  out.resize(n);
  for (RosTransform& t : out) {
    c.header(t.header);
    c.string(t.child_frame_id, "transforms[].child_frame_id");
    t.translation.x() = c.f64("transforms[].transform.translation.x");
    t.translation.y() = c.f64("transforms[].transform.translation.y");
    t.translation.z() = c.f64("transforms[].transform.translation.z");
    const double qx = c.f64("transforms[].transform.rotation.x");
    const double qy = c.f64("transforms[].transform.rotation.y");
    const double qz = c.f64("transforms[].transform.rotation.z");
    const double qw = c.f64("transforms[].transform.rotation.w");
    t.rotation = Eigen::Quaterniond(qw, qx, qy, qz);
  }
  c.finish();
}

void decodeImage(const std::uint8_t* data, std::size_t size, msg::CameraImage& out) {
  Cursor c(data, size);
  c.header(out.header);
  msg::Image& img = out.image;
  img.height = c.u32("height");
  img.width = c.u32("width");
  c.string(img.encoding, "encoding");
  const std::uint8_t big_endian = c.u8("is_bigendian");
  img.step = c.u32("step");
  const auto [pixels, n] = c.byteSpan("data");
  c.finish();
  try {
    formats::checkImageSize({img.width, img.height, "sensor_msgs/Image"}, "image");
  } catch (const InputError& e) {
    throw RosDecodeError(e.what());
  }

  std::size_t bytes_per_pixel = 0;
  if (img.encoding == "mono8") {
    bytes_per_pixel = 1;
  } else if (img.encoding == "rgb8" || img.encoding == "bgr8") {
    bytes_per_pixel = 3;
  } else if (img.encoding == "mono16") {
    bytes_per_pixel = 2;
  } else if (img.encoding == "32FC1") {
    bytes_per_pixel = 4;
  } else {
    throw RosDecodeError("image encoding '" + img.encoding +
                         "' is not supported (mono8, rgb8, bgr8, mono16, 32FC1)");
  }
  if (bytes_per_pixel > 1 && big_endian != 0) {
    throw RosDecodeError("big-endian " + img.encoding + " images are not supported");
  }
  if (std::uint64_t{img.width} * bytes_per_pixel > img.step) {
    throw RosDecodeError("step " + std::to_string(img.step) + " is less than width " +
                         std::to_string(img.width) + " x " + std::to_string(bytes_per_pixel) +
                         " bytes");
  }
  if (std::uint64_t{img.step} * img.height != n) {
    throw RosDecodeError("data has " + std::to_string(n) + " bytes, step x height is " +
                         std::to_string(std::uint64_t{img.step} * img.height));
  }
  img.data.assign(pixels, pixels + n);
}

void decodeCompressedImage(const std::uint8_t* data, std::size_t size, msg::CameraImage& out) {
  Cursor c(data, size);
  c.header(out.header);
  std::string format;
  c.string(format, "format");
  const auto [bytes, n] = c.byteSpan("data");
  c.finish();
  if (n == 0) throw RosDecodeError("compressed image (format '" + format + "') has no data");
  // The decoder allocates what the header claims: read and check it first.
  const auto claimed = formats::encodedImageSize(bytes, n);
  if (!claimed) {
    throw RosDecodeError("compressed image (format '" + format +
                         "'): its data is neither PNG nor JPEG (image_transport's formats)");
  }
  try {
    formats::checkImageSize(*claimed, "compressed image (format '" + format + "')");
  } catch (const InputError& e) {
    throw RosDecodeError(e.what());
  }

  const cv::Mat encoded(1, static_cast<int>(n), CV_8UC1, const_cast<std::uint8_t*>(bytes));
  cv::Mat m;
  try {
    m = cv::imdecode(encoded, cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception& e) {
    throw RosDecodeError("compressed image (format '" + format + "'): " + e.what());
  }
  if (m.empty()) {
    throw RosDecodeError("compressed image (format '" + format + "'): OpenCV cannot decode its " +
                         std::to_string(n) + " bytes");
  }
  msg::Image& img = out.image;
  img.width = static_cast<std::uint32_t>(m.cols);
  img.height = static_cast<std::uint32_t>(m.rows);
  if (m.type() == CV_8UC4) {
    // Drop alpha: Strata images are grey or 3-channel colour.
    img.encoding = "bgr8";
    img.step = img.width * 3;
    img.data.resize(std::size_t{img.step} * img.height);
    for (int r = 0; r < m.rows; ++r) {
      const std::uint8_t* src = m.ptr<std::uint8_t>(r);
      std::uint8_t* dst = img.data.data() + std::size_t{img.step} * r;
      for (int x = 0; x < m.cols; ++x) {
        dst[3 * x] = src[4 * x];
        dst[3 * x + 1] = src[4 * x + 1];
        dst[3 * x + 2] = src[4 * x + 2];
      }
    }
    return;
  }
  if (m.type() == CV_8UC1) {
    img.encoding = "mono8";
  } else if (m.type() == CV_8UC3) {
    img.encoding = "bgr8";  // OpenCV's channel order
  } else if (m.type() == CV_16UC1) {
    img.encoding = "mono16";
  } else {
    throw RosDecodeError("compressed image (format '" + format +
                         "') decodes to an unsupported pixel type (OpenCV type " +
                         std::to_string(m.type()) + ")");
  }
  img.step = static_cast<std::uint32_t>(m.cols * m.elemSize());
  img.data.resize(std::size_t{img.step} * img.height);
  for (int r = 0; r < m.rows; ++r) {
    std::memcpy(img.data.data() + std::size_t{img.step} * r, m.ptr(r), img.step);
  }
}

}  // namespace strata::drivers
