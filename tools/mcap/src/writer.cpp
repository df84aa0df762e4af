#include "p3/mcap/writer.h"

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <stdexcept>
#include <utility>

#include "codec.h"
#include "compression.h"

namespace p3::mcap {

using io::Bytes;

namespace {
double SteadyS() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}
}  // namespace

Writer::Writer(const std::string& path, WriterOptions options)
    : path_(path), options_(std::move(options)) {
  if (!compression::Supported(options_.compression))
    throw Error(path + ": unsupported compression '" + options_.compression + "'");
  file_ = std::fopen(path.c_str(), "wb");
  if (!file_) throw Error(path + ": cannot create: " + std::strerror(errno));
  std::setvbuf(file_, nullptr, _IOFBF, 1 << 20);
  crc_ = &data_crc_;
  emit(kMagic, sizeof(kMagic));
  Bytes header;
  io::putStr(header, options_.profile);
  io::putStr(header, options_.library);
  emitRecord(Op::kHeader, header);
  chunk_.reserve(options_.chunk_size + (1 << 16));
  if (options_.background) worker_ = std::thread([this] { workerLoop(); });
}

Writer::~Writer() {
  try {
    close();
  } catch (const std::exception&) {
    // Destructors must not throw; call close() to see errors.
  }
}

void Writer::fail(const std::string& what) {
  // On the background worker the error reaches the caller through worker_error_ at its next
  // chunk (the first error, not a later "write after close").
  if (!options_.background || std::this_thread::get_id() != worker_.get_id()) failed_ = true;
  if (file_) std::fclose(file_);
  file_ = nullptr;
  throw Error(path_ + ": " + what);
}

void Writer::emit(const void* p, size_t n) {
  if (n == 0) return;
  if (std::fwrite(p, 1, n, file_) != n) fail(std::string("write failed: ") + std::strerror(errno));
  *crc_ = codec::crc32(*crc_, static_cast<const uint8_t*>(p), n);
  pos_ += n;
}

void Writer::emitRecord(Op op, const Bytes& body) {
  const Bytes r = io::record(static_cast<uint8_t>(op), body);
  emit(r.data(), r.size());
}

void Writer::appendToChunk(Op op, const Bytes& body, const void* tail, size_t tail_size) {
  io::putU8(chunk_, static_cast<uint8_t>(op));
  io::putU64(chunk_, body.size() + tail_size);
  io::putRaw(chunk_, body.data(), body.size());
  if (tail_size) io::putRaw(chunk_, tail, tail_size);
  if (!chunk_has_records_) chunk_opened_s_ = SteadyS();
  chunk_has_records_ = true;
}

uint16_t Writer::addSchema(const std::string& name, const std::string& encoding,
                           const std::string& data) {
  if (!isOpen()) throw Error(path_ + ": addSchema after close");
  Schema s{static_cast<uint16_t>(schemas_.size() + 1), name, encoding, data};
  appendToChunk(Op::kSchema, codec::encode(s));
  schemas_[s.id] = s;
  return s.id;
}

uint16_t Writer::addChannel(uint16_t schema_id, const std::string& topic,
                            const std::string& message_encoding,
                            const std::map<std::string, std::string>& metadata) {
  if (!isOpen()) throw Error(path_ + ": addChannel after close");
  if (schema_id != 0 && !schemas_.count(schema_id)) {
    throw Error(path_ + ": channel " + topic + " refers to unknown schema " +
                std::to_string(schema_id));
  }
  Channel c{static_cast<uint16_t>(channels_.size() + 1), schema_id, topic, message_encoding,
            metadata};
  appendToChunk(Op::kChannel, codec::encode(c));
  channels_[c.id] = c;
  return c.id;
}

void Writer::write(const MessageView& m) {
  if (!isOpen()) throw Error(path_ + ": write after close");
  if (!channels_.count(m.channel_id)) {
    throw Error(path_ + ": message on unknown channel " + std::to_string(m.channel_id));
  }
  const bool first_in_chunk = chunk_index_.empty();
  chunk_index_[m.channel_id].emplace_back(m.log_time, chunk_.size());
  appendToChunk(Op::kMessage, codec::encodeMessageHead(m), m.data, m.size);
  chunk_start_time_ = first_in_chunk ? m.log_time : std::min(chunk_start_time_, m.log_time);
  chunk_end_time_ = first_in_chunk ? m.log_time : std::max(chunk_end_time_, m.log_time);

  if (stats_.message_count == 0 || m.log_time < stats_.message_start_time) {
    stats_.message_start_time = m.log_time;
  }
  stats_.message_end_time = std::max(stats_.message_end_time, m.log_time);
  ++stats_.message_count;
  ++stats_.channel_message_counts[m.channel_id];
  if (chunk_.size() >= options_.chunk_size) {
    flushChunk();
  } else {
    poll();
  }
}

void Writer::poll() {
  if (isOpen() && chunk_has_records_ && options_.chunk_max_age_s > 0 &&
      SteadyS() - chunk_opened_s_ >= options_.chunk_max_age_s) {
    flushChunk();
  }
}

// Hands the open chunk to writeChunk(): at once, or through the worker's queue (background).
void Writer::flushChunk() {
  if (!chunk_has_records_) return;
  ChunkJob job;
  job.has_messages = !chunk_index_.empty();
  job.start_time = chunk_start_time_;
  job.end_time = chunk_end_time_;
  job.records.swap(chunk_);
  job.index.swap(chunk_index_);
  chunk_.clear();
  chunk_.reserve(options_.chunk_size + (1 << 16));
  chunk_index_.clear();
  chunk_has_records_ = false;
  if (!options_.background) {
    writeChunk(job, &packed_);
    return;
  }
  std::unique_lock<std::mutex> lock(queue_mutex_);
  // At most two chunks wait: memory stays bounded and a slow disk slows the producer.
  queue_cv_.wait(lock, [&] { return queue_.size() < 2 || !worker_error_.empty(); });
  if (!worker_error_.empty()) {
    failed_ = true;
    throw Error(path_ + ": " + worker_error_);
  }
  queue_.push_back(std::move(job));
  queue_cv_.notify_all();
}

void Writer::workerLoop() {
  while (true) {
    ChunkJob job;
    {
      std::unique_lock<std::mutex> lock(queue_mutex_);
      queue_cv_.wait(lock, [&] { return !queue_.empty() || stop_worker_; });
      if (queue_.empty()) return;
      job = std::move(queue_.front());
      queue_.pop_front();
    }
    queue_cv_.notify_all();  // room in the queue
    std::string error;
    if (worker_error_.empty()) {  // after an error the file is closed: later chunks are lost
      try {
        writeChunk(job, &worker_packed_);
      } catch (const std::exception& e) {
        error = e.what();
      }
    }
    if (!error.empty()) {
      std::lock_guard<std::mutex> lock(queue_mutex_);
      worker_error_ = error;
      queue_cv_.notify_all();
    }
  }
}

// Chunk record, then one Message Index per channel present in the chunk (spec "Chunk").
void Writer::writeChunk(const ChunkJob& job, std::vector<uint8_t>* packed) {
  ChunkIndex ci;
  ci.message_start_time = job.has_messages ? job.start_time : 0;
  ci.message_end_time = job.has_messages ? job.end_time : 0;
  ci.chunk_start_offset = pos_;
  ci.compression = options_.compression;
  ci.uncompressed_size = job.records.size();
  const uint8_t* records = job.records.data();
  size_t records_size = job.records.size();
  if (!options_.compression.empty()) {
    try {
      compression::Compress(options_.compression, job.records.data(), job.records.size(),
                            options_.compression_level, packed);
    } catch (const std::runtime_error& e) {
      fail(e.what());
    }
    records = packed->data();
    records_size = packed->size();
  }
  ci.compressed_size = records_size;
  chunk_bytes_in_ += job.records.size();

  Bytes head;
  io::putU64(head, ci.message_start_time);
  io::putU64(head, ci.message_end_time);
  io::putU64(head, job.records.size());                                       // uncompressed_size
  io::putU32(head, codec::crc32(0, job.records.data(), job.records.size()));  // uncompressed
  io::putStr(head, options_.compression);
  io::putU64(head, records_size);  // records length (compressed)
  Bytes rec;
  io::putU8(rec, static_cast<uint8_t>(Op::kChunk));
  io::putU64(rec, head.size() + records_size);
  io::putRaw(rec, head.data(), head.size());
  emit(rec.data(), rec.size());
  emit(records, records_size);
  ci.chunk_length = pos_ - ci.chunk_start_offset;

  const uint64_t index_start = pos_;
  for (const auto& [channel, entries] : job.index) {
    ci.message_index_offsets[channel] = pos_;
    Bytes body;
    io::putU16(body, channel);
    io::putU32(body, static_cast<uint32_t>(entries.size() * 16));
    for (const auto& [t, off] : entries) {
      io::putU64(body, t);
      io::putU64(body, off);
    }
    emitRecord(Op::kMessageIndex, body);
  }
  ci.message_index_length = pos_ - index_start;
  chunk_indexes_.push_back(std::move(ci));
  // A closed chunk reaches the OS at once: a killed writer loses only the open chunk.
  if (std::fflush(file_) != 0) fail(std::string("write failed: ") + std::strerror(errno));
}

void Writer::stopWorker() {
  if (!worker_.joinable()) return;
  {
    std::lock_guard<std::mutex> lock(queue_mutex_);
    stop_worker_ = true;
  }
  queue_cv_.notify_all();
  worker_.join();  // the worker writes every queued chunk before it returns
}

void Writer::close() {
  if (closed_) return;
  closed_ = true;
  std::string error;
  try {
    if (!failed_) flushChunk();
  } catch (const Error& e) {
    error = e.what();
  }
  stopWorker();
  if (error.empty() && !worker_error_.empty()) error = path_ + ": " + worker_error_;
  if (error.empty() && (failed_ || !file_)) error = path_ + ": not completed after a write error";
  if (!error.empty()) {
    if (file_) std::fclose(file_);
    file_ = nullptr;
    throw Error(error);
  }
  Bytes data_end;
  io::putU32(data_end, data_crc_);  // CRC of every byte before this record (spec "Data End")
  emitRecord(Op::kDataEnd, data_end);
  writeSummary();
  if (std::fclose(file_) != 0) {
    file_ = nullptr;
    throw Error(path_ + ": close failed: " + std::strerror(errno));
  }
  file_ = nullptr;
}

// Summary groups (schemas, channels, statistics, chunk indexes), their Summary Offsets and the
// Footer, whose CRC covers the summary up to and including summary_offset_start.
void Writer::writeSummary() {
  summary_crc_ = 0;
  crc_ = &summary_crc_;
  const uint64_t summary_start = pos_;
  std::vector<SummaryOffset> offsets;
  auto group = [&](Op op, const std::vector<Bytes>& bodies) {
    if (bodies.empty()) return;
    const uint64_t start = pos_;
    for (const Bytes& b : bodies) emitRecord(op, b);
    offsets.push_back({static_cast<uint8_t>(op), start, pos_ - start});
  };
  std::vector<Bytes> bodies;
  for (const auto& [id, s] : schemas_) bodies.push_back(codec::encode(s));
  group(Op::kSchema, bodies);
  bodies.clear();
  for (const auto& [id, c] : channels_) bodies.push_back(codec::encode(c));
  group(Op::kChannel, bodies);
  stats_.schema_count = static_cast<uint16_t>(schemas_.size());
  stats_.channel_count = static_cast<uint32_t>(channels_.size());
  stats_.chunk_count = static_cast<uint32_t>(chunk_indexes_.size());
  group(Op::kStatistics, {codec::encode(stats_)});
  bodies.clear();
  for (const auto& ci : chunk_indexes_) bodies.push_back(codec::encode(ci));
  group(Op::kChunkIndex, bodies);

  const uint64_t summary_offset_start = pos_;
  for (const auto& o : offsets) emitRecord(Op::kSummaryOffset, codec::encode(o));

  Bytes footer;
  io::putU8(footer, static_cast<uint8_t>(Op::kFooter));
  io::putU64(footer, 20);
  io::putU64(footer, summary_start);
  io::putU64(footer, summary_offset_start);
  emit(footer.data(), footer.size());
  Bytes tail;
  io::putU32(tail, summary_crc_);
  io::putRaw(tail, kMagic, sizeof(kMagic));
  emit(tail.data(), tail.size());
}

}  // namespace p3::mcap
