#include "mjpeg_file_reader.h"

extern "C" {
#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
#include <libavutil/avutil.h>
}

#include <cmath>
#include <limits>

namespace toonface::detail {

namespace {

double to_double(AVRational r) { return r.den != 0 ? static_cast<double>(r.num) / r.den : 0.0; }

}  // namespace

std::unique_ptr<MjpegFileReader> MjpegFileReader::open_if_mjpeg(const std::string& path) {
  std::unique_ptr<MjpegFileReader> reader(new MjpegFileReader());
  if (avformat_open_input(&reader->format_, path.c_str(), nullptr, nullptr) < 0) return nullptr;
  if (avformat_find_stream_info(reader->format_, nullptr) < 0) return nullptr;
  // The first video stream, as OpenCV's FFmpeg back end picks it (a cover picture is not video).
  for (unsigned i = 0; i < reader->format_->nb_streams; ++i) {
    const AVStream* stream = reader->format_->streams[i];
    if (stream->codecpar->codec_type == AVMEDIA_TYPE_VIDEO &&
        !(stream->disposition & AV_DISPOSITION_ATTACHED_PIC)) {
      reader->stream_ = static_cast<int>(i);
      break;
    }
  }
  if (reader->stream_ < 0) return nullptr;
  AVStream* stream = reader->format_->streams[reader->stream_];
  if (stream->codecpar->codec_id != AV_CODEC_ID_MJPEG) return nullptr;
  reader->packet_ = av_packet_alloc();
  if (!reader->packet_) return nullptr;

  reader->size_ = {stream->codecpar->width, stream->codecpar->height};
  reader->time_base_s_ = to_double(stream->time_base);
  reader->start_time_ = stream->start_time == AV_NOPTS_VALUE ? 0 : stream->start_time;
  reader->fps_ = to_double(av_guess_frame_rate(reader->format_, stream, nullptr));
  if (reader->fps_ <= 0.0) reader->fps_ = to_double(stream->avg_frame_rate);
  // As OpenCV's CAP_PROP_FRAME_COUNT: the stream's count, else the duration at the nominal rate.
  long count = static_cast<long>(stream->nb_frames);
  if (count <= 0) {
    double duration_s = reader->format_->duration != AV_NOPTS_VALUE
                            ? static_cast<double>(reader->format_->duration) / AV_TIME_BASE
                            : 0.0;
    if (duration_s <= 0.0 && stream->duration != AV_NOPTS_VALUE)
      duration_s = static_cast<double>(stream->duration) * reader->time_base_s_;
    count = std::isfinite(duration_s * reader->fps_) ? std::lround(duration_s * reader->fps_) : 0;
  }
  reader->container_count_ = std::max(0L, count);
  return reader;
}

MjpegFileReader::~MjpegFileReader() {
  av_packet_free(&packet_);
  avformat_close_input(&format_);
}

bool MjpegFileReader::read(MjpegPacket& packet) {
  while (true) {
    av_packet_unref(packet_);
    int result = av_read_frame(format_, packet_);
    if (result < 0) {
      end_error_.clear();
      if (result != AVERROR_EOF) {
        char text[AV_ERROR_MAX_STRING_SIZE] = {};
        av_strerror(result, text, sizeof text);
        end_error_ = text;
      }
      return false;
    }
    if (packet_->stream_index != stream_ || packet_->size <= 0) continue;
    packet.data = packet_->data;
    packet.size = static_cast<std::size_t>(packet_->size);
    std::int64_t time = packet_->pts != AV_NOPTS_VALUE ? packet_->pts : packet_->dts;
    packet.timestamp_s = time == AV_NOPTS_VALUE ? std::numeric_limits<double>::quiet_NaN()
                                                : static_cast<double>(time - start_time_) * time_base_s_;
    return true;
  }
}

}  // namespace toonface::detail
