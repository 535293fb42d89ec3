// The sidecar's framed binary protocol (docs/sidecar.md), the Node side of
// host/sidecar/protocol.h. Every message is a 24-byte little-endian header,
// then `jsonBytes` of UTF-8 JSON, then `dataBytes` of binary tensor data.
// Reads and writes are synchronous on file descriptors 0 and 1: the sidecar
// does one thing at a time, and a blocking read is the simplest correct
// way to wait for the next request.
import fs from 'node:fs';

export const MAGIC = 0x43534653;  // "SFSC" as bytes
export const VERSION = 1;
export const HEADER_BYTES = 24;
export const MAX_JSON_BYTES = 16 * 1024 * 1024;
export const MAX_DATA_BYTES = 4 * 1024 * 1024 * 1024;

export const Type = Object.freeze({
  HELLO: 1,
  LOAD: 2,
  LOADED: 3,
  INFER: 4,
  RESULT: 5,
  SHUTDOWN: 6,
  BYE: 7,
  ERROR: 8,
});

// Reads exactly `n` bytes from `fd` into `buffer` at `offset`. Returns
// false on end of input before the first byte; throws on a short read.
function readExact(fd, buffer, offset, n) {
  let done = 0;
  while (done < n) {
    let got;
    try {
      got = fs.readSync(fd, buffer, offset + done, n - done, null);
    } catch (e) {
      if (e.code === 'EAGAIN') continue;  // a non-blocking pipe: try again
      if (e.code === 'EOF') got = 0;
      else throw e;
    }
    if (got === 0) {
      if (done === 0) return false;
      throw new Error(`input ended inside a message (${done} of ${n} bytes)`);
    }
    done += got;
  }
  return true;
}

// The next message from `fd`, or null at the end of input. A header that is
// not ours is an error: the stream cannot be resynchronised after it.
export function readMessage(fd) {
  const header = Buffer.alloc(HEADER_BYTES);
  if (!readExact(fd, header, 0, HEADER_BYTES)) return null;
  const magic = header.readUInt32LE(0);
  const version = header.readUInt16LE(4);
  const type = header.readUInt16LE(6);
  const sequence = header.readUInt32LE(8);
  const jsonBytes = header.readUInt32LE(12);
  const dataBytes = Number(header.readBigUInt64LE(16));
  if (magic !== MAGIC) throw new Error(`bad magic 0x${magic.toString(16)} (expected 0x${MAGIC.toString(16)})`);
  if (version !== VERSION) throw new Error(`protocol version ${version}, this sidecar speaks ${VERSION}`);
  if (jsonBytes > MAX_JSON_BYTES) throw new Error(`JSON part of ${jsonBytes} bytes is over the limit`);
  if (dataBytes > MAX_DATA_BYTES) throw new Error(`data part of ${dataBytes} bytes is over the limit`);
  const jsonBuffer = Buffer.alloc(jsonBytes);
  if (jsonBytes > 0 && !readExact(fd, jsonBuffer, 0, jsonBytes)) throw new Error('input ended inside a message');
  // Its own ArrayBuffer at offset 0, so typed-array views of tensors at
  // 8-byte-aligned offsets are aligned.
  const data = Buffer.allocUnsafeSlow(dataBytes);
  if (dataBytes > 0 && !readExact(fd, data, 0, dataBytes)) throw new Error('input ended inside a message');
  const json = jsonBytes > 0 ? JSON.parse(jsonBuffer.toString('utf8')) : {};
  return { type, sequence, json, data };
}

function writeAll(fd, buffer) {
  let done = 0;
  while (done < buffer.length) {
    try {
      done += fs.writeSync(fd, buffer, done, buffer.length - done);
    } catch (e) {
      if (e.code !== 'EAGAIN') throw e;
    }
  }
}

// Writes one message: header, JSON, then each of `chunks` (Buffers or typed
// arrays) in order; their total length is the data part.
export function writeMessage(fd, type, sequence, json, chunks = []) {
  const jsonBuffer = Buffer.from(JSON.stringify(json), 'utf8');
  const views = chunks.map((c) => (Buffer.isBuffer(c) ? c : Buffer.from(c.buffer, c.byteOffset, c.byteLength)));
  const dataBytes = views.reduce((n, v) => n + v.length, 0);
  const header = Buffer.alloc(HEADER_BYTES);
  header.writeUInt32LE(MAGIC, 0);
  header.writeUInt16LE(VERSION, 4);
  header.writeUInt16LE(type, 6);
  header.writeUInt32LE(sequence >>> 0, 8);
  header.writeUInt32LE(jsonBuffer.length, 12);
  header.writeBigUInt64LE(BigInt(dataBytes), 16);
  writeAll(fd, Buffer.concat([header, jsonBuffer]));
  for (const v of views) writeAll(fd, v);
}
