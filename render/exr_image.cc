#include "render/exr_image.h"

#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfIO.h>
#include <ImfInputFile.h>
#include <ImfOutputFile.h>
#include <ImfStandardAttributes.h>
#include <half.h>

#include <algorithm>
#include <cstring>
#include <exception>
#include <vector>

namespace cellar {
namespace {

// An OpenEXR output stream into memory: OpenEXR writes the scanlines, then seeks back to the
// offset table; the whole file is then handed to the OutputFile in one write.
class MemoryOStream : public Imf::OStream {
 public:
  MemoryOStream() : Imf::OStream("memory") {}
  void write(const char c[], int n) override {
    const size_t end = pos_ + size_t(n);
    if (end > bytes_.size()) bytes_.resize(end);
    std::memcpy(bytes_.data() + pos_, c, size_t(n));
    pos_ = end;
  }
  uint64_t tellp() override { return pos_; }
  void seekp(uint64_t pos) override { pos_ = size_t(pos); }
  const std::vector<char>& bytes() const { return bytes_; }

 private:
  std::vector<char> bytes_;
  size_t pos_ = 0;
};

const char* const kChannels[3] = {"R", "G", "B"};

}  // namespace

const char* ExrPixelTypeName(ExrPixelType t) { return t == ExrPixelType::kHalf ? "half" : "float"; }

Status WriteExr(const Image& image, ExrPixelType type, OutputFile* out) {
  const std::string& path = out->path();
  if (image.width <= 0 || image.height <= 0) {
    return Status::InvalidArgument("cannot write " + path + ": empty image (" +
                                   std::to_string(image.width) + "x" +
                                   std::to_string(image.height) + ")");
  }
  const size_t n = size_t(image.width) * size_t(image.height);
  if (image.rgb.size() != 3 * n) {
    return Status::InvalidArgument("cannot write " + path + ": image holds " +
                                   std::to_string(image.rgb.size()) + " floats for " +
                                   std::to_string(image.width) + "x" +
                                   std::to_string(image.height) + " pixels");
  }
  if (out->stream() == nullptr) return Status::IOError(path + ": not open for writing");
  MemoryOStream memory;
  // OpenEXR reports errors by exceptions (Iex::BaseExc, std::exception's); none leaves here.
  try {
    Imf::Header header(image.width, image.height);
    header.compression() = Imf::ZIP_COMPRESSION;
    Imf::addChromaticities(header, Imf::Chromaticities());  // Rec. 709 primaries, D65 white
    Imf::addWhiteLuminance(header, 683.0f);
    const Imf::PixelType pixel = type == ExrPixelType::kHalf ? Imf::HALF : Imf::FLOAT;
    for (const char* c : kChannels) header.channels().insert(c, Imf::Channel(pixel));
    Imf::FrameBuffer frame;
    std::vector<half> halves;
    if (type == ExrPixelType::kHalf) {
      halves.resize(3 * n);
      for (size_t i = 0; i < 3 * n; ++i) halves[i] = half(image.rgb[i]);
      for (int k = 0; k < 3; ++k) {
        frame.insert(kChannels[k], Imf::Slice(Imf::HALF, reinterpret_cast<char*>(halves.data() + k),
                                              3 * sizeof(half), 3 * sizeof(half) * image.width));
      }
    } else {
      // OpenEXR only reads through the slice's pointer when writing.
      char* base = reinterpret_cast<char*>(const_cast<float*>(image.rgb.data()));
      for (int k = 0; k < 3; ++k) {
        frame.insert(kChannels[k], Imf::Slice(Imf::FLOAT, base + k * sizeof(float),
                                              3 * sizeof(float), 3 * sizeof(float) * image.width));
      }
    }
    Imf::OutputFile file(memory, header, /*numThreads=*/1);
    file.setFrameBuffer(frame);
    file.writePixels(image.height);
  } catch (const std::exception& e) {
    return Status::IOError(path + ": OpenEXR: " + e.what());
  }
  const std::vector<char>& bytes = memory.bytes();
  if (std::fwrite(bytes.data(), 1, bytes.size(), out->stream()) != bytes.size()) {
    Status finished = out->Finish();
    return finished.ok() ? Status::IOError(path + ": write failed") : finished;
  }
  return out->Finish();
}

Status ReadExr(const std::string& path, Image* image) {
  try {
    Imf::InputFile file(path.c_str(), /*numThreads=*/1);
    const Imath::Box2i window = file.header().dataWindow();
    const int width = window.max.x - window.min.x + 1;
    const int height = window.max.y - window.min.y + 1;
    std::vector<float> rgb(3 * size_t(width) * size_t(height));
    Imf::FrameBuffer frame;
    // Slices are addressed by absolute pixel coordinates: the base is shifted by the window's
    // origin.
    char* base =
        reinterpret_cast<char*>(rgb.data()) -
        (ptrdiff_t(window.min.x) + ptrdiff_t(window.min.y) * width) * 3 * ptrdiff_t(sizeof(float));
    for (int k = 0; k < 3; ++k) {
      frame.insert(kChannels[k], Imf::Slice(Imf::FLOAT, base + k * sizeof(float), 3 * sizeof(float),
                                            3 * sizeof(float) * width, 1, 1, 0.0));
    }
    file.setFrameBuffer(frame);
    file.readPixels(window.min.y, window.max.y);
    image->width = width;
    image->height = height;
    image->rgb = std::move(rgb);
  } catch (const std::exception& e) {
    return Status::IOError(path + ": " + e.what());
  }
  return Status::OK();
}

uint64_t ExrWriteMemoryBytes(int width, int height, ExrPixelType type) {
  const uint64_t pixels = uint64_t(std::max(width, 0)) * uint64_t(std::max(height, 0));
  const uint64_t channel_bytes = type == ExrPixelType::kHalf ? 2 : 4;
  const uint64_t converted = type == ExrPixelType::kHalf ? 3 * channel_bytes * pixels : 0;
  return converted + 3 * channel_bytes * pixels + (uint64_t(1) << 20);
}

}  // namespace cellar
