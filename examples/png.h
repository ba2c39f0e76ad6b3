/* png.h - header-only PNG writer for the arpr examples: 8-bit RGB, zlib
   stream of stored (uncompressed) deflate blocks, CRC32 and Adler32 by
   hand. Shows that writing a viewable image needs no library.

   static int  png_write(const char *path, int w, int h, const unsigned char *rgb);
   static void png_from_float(const float *img, int w, int h, unsigned char *rgb);

   All functions are static and prefixed png_. */
#ifndef PNG_H
#define PNG_H

#if defined(__GNUC__) || defined(__clang__)
#define PNG__FN static __attribute__((unused))
#else
#define PNG__FN static
#endif

#include <errno.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>

typedef struct png__out {
  FILE *f;
  uint32_t crc;       /* running CRC of the current chunk */
  uint32_t a1, a2;    /* running Adler32 of the zlib payload */
  int err;
  uint32_t table[256]; /* CRC32 table, built per call: no shared state */
} png__out;

PNG__FN uint32_t png__crc_table(int n) {
  uint32_t c = (uint32_t)n;
  int k;
  for (k = 0; k < 8; k++) c = (c & 1) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
  return c;
}

PNG__FN void png__bytes(png__out *o, const unsigned char *p, size_t n) {
  size_t i;
  for (i = 0; i < n; i++) o->crc = o->table[(o->crc ^ p[i]) & 0xFF] ^ (o->crc >> 8);
  if (fwrite(p, 1, n, o->f) != n) o->err = 1;
}

PNG__FN void png__u32(png__out *o, uint32_t v) {
  unsigned char b[4];
  b[0] = (unsigned char)(v >> 24); b[1] = (unsigned char)(v >> 16);
  b[2] = (unsigned char)(v >> 8); b[3] = (unsigned char)v;
  png__bytes(o, b, 4);
}

/* Chunk header: length (not in the CRC), then the type, which starts it. */
PNG__FN void png__chunk_begin(png__out *o, uint32_t len, const char *type) {
  png__u32(o, len);
  o->crc = 0xFFFFFFFFu;
  png__bytes(o, (const unsigned char *)type, 4);
}

PNG__FN void png__chunk_end(png__out *o) { png__u32(o, o->crc ^ 0xFFFFFFFFu); }

/* zlib payload bytes: also summed into Adler32 */
PNG__FN void png__data(png__out *o, const unsigned char *p, size_t n) {
  size_t i;
  for (i = 0; i < n; i++) {
    o->a1 = (o->a1 + p[i]) % 65521u;
    o->a2 = (o->a2 + o->a1) % 65521u;
  }
  png__bytes(o, p, n);
}

/* Starts a stored deflate block of len bytes (final when last). */
PNG__FN void png__block_header(png__out *o, size_t len, int last) {
  unsigned char b[5];
  b[0] = (unsigned char)(last ? 1 : 0);
  b[1] = (unsigned char)(len & 0xFF); b[2] = (unsigned char)(len >> 8);
  b[3] = (unsigned char)(~len & 0xFF); b[4] = (unsigned char)((~len >> 8) & 0xFF);
  png__bytes(o, b, 5);
}

/* Streams the filtered scanlines (filter byte 0 + row) as stored blocks. */
PNG__FN void png__idat_payload(png__out *o, int w, const unsigned char *rgb, size_t raw) {
  size_t row = 1 + 3 * (size_t)w, done = 0, left = 0;
  int y = 0;
  size_t x = 0; /* position inside the current row */
  static const unsigned char zero = 0;
  while (done < raw) {
    size_t block = raw - done > 65535 ? 65535 : raw - done;
    png__block_header(o, block, done + block == raw);
    for (left = block; left > 0;) {
      size_t n;
      if (x == 0) { png__data(o, &zero, 1); x = 1; left--; continue; }
      n = row - x < left ? row - x : left;
      png__data(o, rgb + (size_t)y * 3 * (size_t)w + (x - 1), n);
      x += n; left -= n;
      if (x == row) { x = 0; y++; }
    }
    done += block;
  }
}

/* Writes rgb (w*h*3 bytes, row-major, top row first) as an 8-bit RGB PNG.
   Returns 0, or -1 with errno set (EINVAL for bad sizes, else from stdio). */
PNG__FN int png_write(const char *path, int w, int h, const unsigned char *rgb) {
  static const unsigned char sig[8] = {137, 80, 78, 71, 13, 10, 26, 10};
  unsigned char ihdr[5] = {8, 2, 0, 0, 0}; /* depth 8, RGB, deflate, no filter, no interlace */
  unsigned char zhead[2] = {0x78, 0x01};
  png__out o;
  size_t raw, blocks, zlen;
  int saved, k;
  if (!path || !rgb || w <= 0 || h <= 0 || w > 100000 || h > 100000) { errno = EINVAL; return -1; }
  raw = (size_t)h * (1 + 3 * (size_t)w);
  blocks = (raw + 65534) / 65535;
  zlen = 2 + raw + 5 * blocks + 4;
  if (zlen > 0x7FFFFFFFu) { errno = EINVAL; return -1; }
  o.f = fopen(path, "wb");
  if (!o.f) return -1;
  o.err = 0; o.a1 = 1; o.a2 = 0; o.crc = 0;
  for (k = 0; k < 256; k++) o.table[k] = png__crc_table(k);
  if (fwrite(sig, 1, 8, o.f) != 8) o.err = 1;
  png__chunk_begin(&o, 13, "IHDR");
  png__u32(&o, (uint32_t)w); png__u32(&o, (uint32_t)h);
  png__bytes(&o, ihdr, 5);
  png__chunk_end(&o);
  png__chunk_begin(&o, (uint32_t)zlen, "IDAT");
  png__bytes(&o, zhead, 2);
  png__idat_payload(&o, w, rgb, raw);
  png__u32(&o, (o.a2 << 16) | o.a1);
  png__chunk_end(&o);
  png__chunk_begin(&o, 0, "IEND");
  png__chunk_end(&o);
  saved = errno;
  if (fclose(o.f) != 0) o.err = 1; else if (o.err) errno = saved ? saved : EIO;
  return o.err ? -1 : 0;
}

/* Tonemaps linear RGB floats (w*h*3) to 8-bit: clamp to [0,1], gamma 2.2.
   NaN becomes 0. */
PNG__FN void png_from_float(const float *img, int w, int h, unsigned char *rgb) {
  size_t i, n = (size_t)w * (size_t)h * 3;
  for (i = 0; i < n; i++) {
    float v = img[i];
    if (!(v > 0.0f)) v = 0.0f;
    if (v > 1.0f) v = 1.0f;
    rgb[i] = (unsigned char)(pow((double)v, 1.0 / 2.2) * 255.0 + 0.5);
  }
}

#endif /* PNG_H */
