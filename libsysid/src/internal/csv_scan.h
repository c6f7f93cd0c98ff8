// The CSV reader's scanning kernels (csv.cc): the count of line breaks (CountLines), and the fast
// path for a decimal number: the plain forms a data logger writes
// ("-0.0003428639236", "12", "1.5e-3") converted with Clinger's fast path [Clinger1990]; every
// other form is left to std::from_chars, which the reader then calls.
//
// Method (W. D. Clinger, "How to read floating point numbers accurately", PLDI 1990, and the
// same first step of fast_float, which libstdc++ 12's std::from_chars uses): a decimal
// m * 10^e with an integer m <= 2^53 and |e| <= 22 has both m and 10^|e| exactly representable in
// double (5^22 < 2^53), so the one IEEE-754 multiplication or division m * 10^e, m / 10^-e is the
// correctly rounded result, bit for bit what a correctly rounding parser (from_chars) returns.
// This assumes the default rounding mode (round to nearest, ties to even) and SSE2 arithmetic
// (no x87 excess precision: x86-64), as the rest of the library does.
//
// Accepted here: [-]D*[.D*][(e|E)[+|-]D{1,5}] with at least one mantissa digit, at most 19
// mantissa digits (leading zeros included, so that m cannot wrap), m <= 2^53 and the resulting
// exponent in [-22, 22]. The fraction's first 8 digits and the next 1..7 are converted with SWAR
// (8 bytes a step), the rest digit by digit. A '+', "inf", "nan", a hexadecimal or a longer number
// returns nullptr (not a failure: the caller asks from_chars). Where a number is accepted, the end
// pointer is the one from_chars returns: the grammar is the same, and an 'e' without exponent
// digits (where from_chars stops before the 'e') is left to from_chars. Tested against
// std::from_chars bit for bit, and CountLines against std::count (tests/sysid/csv_test.cc,
// CsvScanTest).
#ifndef SYSID_INTERNAL_CSV_SCAN_H_
#define SYSID_INTERNAL_CSV_SCAN_H_

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstring>
#if defined(__SSE2__) && defined(__x86_64__)
#include <emmintrin.h>
#endif

namespace sysid::internal {

/// The number of '\n' bytes in [p, end); *nul is set when there is a '\0' among them. SSE2:
/// 16 bytes a step, the line breaks summed per byte lane (at most 255 steps) and then across the
/// lanes with psadbw; the rest byte by byte.
inline long CountLines(const char* p, const char* end, bool* nul) {
  long count = 0;
  bool any_nul = false;
#if defined(__SSE2__) && defined(__x86_64__)
  const __m128i newline = _mm_set1_epi8('\n');
  const __m128i zero = _mm_setzero_si128();
  __m128i nuls = zero;
  while (end - p >= 16) {
    const std::ptrdiff_t steps = std::min<std::ptrdiff_t>((end - p) / 16, 255);
    __m128i lanes = zero;  // each byte lane counts up to 255 line breaks
    for (std::ptrdiff_t k = 0; k < steps; ++k, p += 16) {
      const __m128i v = _mm_loadu_si128(reinterpret_cast<const __m128i*>(p));
      lanes = _mm_sub_epi8(lanes, _mm_cmpeq_epi8(v, newline));  // a match is -1
      nuls = _mm_or_si128(nuls, _mm_cmpeq_epi8(v, zero));
    }
    const __m128i sums = _mm_sad_epu8(lanes, zero);  // two 64-bit sums of 8 lanes
    count += static_cast<long>(_mm_cvtsi128_si64(sums)) +
             static_cast<long>(_mm_cvtsi128_si64(_mm_unpackhi_epi64(sums, sums)));
  }
  any_nul = _mm_movemask_epi8(nuls) != 0;
#endif
  for (; p < end; ++p) {
    count += *p == '\n';
    any_nul |= *p == '\0';
  }
  *nul = any_nul;
  return count;
}

// 10^k, k = 0..22: all exact in double.
inline constexpr double kExactPow10[23] = {1e0,  1e1,  1e2,  1e3,  1e4,  1e5,  1e6,  1e7,
                                           1e8,  1e9,  1e10, 1e11, 1e12, 1e13, 1e14, 1e15,
                                           1e16, 1e17, 1e18, 1e19, 1e20, 1e21, 1e22};

/// Whether the 8 bytes of v (loaded little-endian from text) are all ASCII digits: each byte has
/// the high nibble 3 (0x30..0x3F), and so has the byte plus 6 (at most 0x39). A byte >= 0xFA
/// that carries into the next one fails the first test itself.
inline bool AreEightDigits(std::uint64_t v) {
  constexpr std::uint64_t kHigh = 0xF0F0F0F0F0F0F0F0;
  return ((v & kHigh) | (((v + 0x0606060606060606) & kHigh) >> 4)) == 0x3333333333333333;
}

/// The value of 8 ASCII digits in v (first digit in the lowest byte). SWAR: the bytes become
/// digits d0..d7; v * 10 + (v >> 8) puts the pairs 10 d0 + d1, 10 d2 + d3, ... in the even bytes
/// (each <= 99: no carry); the two products then give, above bit 32,
/// 10^6 P0 + 10^4 P1 + 100 P2 + P3 for the pairs P0..P3 (below bit 32 only 100 P0 + P1).
inline std::uint32_t EightDigitsValue(std::uint64_t v) {
  v -= 0x3030303030303030;
  v = v * 10 + (v >> 8);
  constexpr std::uint64_t kPairs = 0x000000FF000000FF;  // P0 and P2; P1 and P3 after >> 16
  constexpr std::uint64_t kMul02 = 100 + (std::uint64_t{1000000} << 32);
  constexpr std::uint64_t kMul13 = 1 + (std::uint64_t{10000} << 32);
  const std::uint64_t sum = ((v & kPairs) * kMul02) + (((v >> 16) & kPairs) * kMul13);
  return static_cast<std::uint32_t>(sum >> 32);
}

/// 10^k, k = 0..8, as integers.
inline constexpr std::uint64_t kPow10Int[9] = {1,      10,      100,      1000,     10000,
                                               100000, 1000000, 10000000, 100000000};

/// Whether c is an ASCII digit; *d is then its value.
inline bool Digit(char c, unsigned* d) {
  *d = static_cast<unsigned char>(c) - unsigned{'0'};
  return *d < 10;
}

/// The plain decimal at p, as described above. With kTerminated, the caller guarantees a '\n'
/// somewhere in [p, end): every run of digits, and every character the parser steps over (a
/// sign, a dot, an 'e'), then ends before it, so that the per-character loops need no bound
/// check (the 8-byte loads still check theirs). Both forms accept the same text and give the
/// same value.
template <bool kTerminated>
inline const char* ParseDecimal(const char* p, const char* end, double* value) {
  auto more = [end](const char* q) { return kTerminated || q < end; };
  const char* q = p;
  const bool negative = more(q) && *q == '-';
  if (negative) ++q;
  std::uint64_t m = 0;
  unsigned d = 0;
  const char* const int_begin = q;
  while (more(q) && Digit(*q, &d)) {
    m = m * 10 + d;  // wraps only past 19 digits: refused below
    ++q;
  }
  long digits = q - int_begin;
  long exponent = 0;
  if (more(q) && *q == '.') {
    ++q;
    const char* const frac_begin = q;
#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__
    if (end - q >= 8) {  // the first 8 digits of a long fraction at once
      std::uint64_t v;
      std::memcpy(&v, q, 8);
      if (AreEightDigits(v)) {
        m = m * 100000000 + EightDigitsValue(v);
        q += 8;
        // The next 1..7 digits at once: the first byte that is not a digit (a zero byte of
        // not_digit is a digit: the AreEightDigits test per byte; a carry from a byte >= 0xFA
        // only reaches bytes after it) gives n, and the n digits are shifted to the top of the
        // word with '0's below them, for one EightDigitsValue. No branch per digit (whose exit
        // the processor mispredicts when the lengths vary): fewer cycles, a few more
        // instructions. Eight digits (not_digit == 0) are left to the loop below.
        if (end - q >= 8) {
          std::memcpy(&v, q, 8);
          constexpr std::uint64_t kHigh = 0xF0F0F0F0F0F0F0F0;
          const std::uint64_t not_digit =
              ((v & kHigh) | (((v + 0x0606060606060606) & kHigh) >> 4)) ^ 0x3333333333333333;
          if (not_digit != 0) {
            const int n = __builtin_ctzll(not_digit) >> 3;  // digits before the first non-digit
            if (n > 0) {
              const int shift = 8 * (8 - n);  // 8..56
              m = m * kPow10Int[n] +
                  EightDigitsValue((v << shift) | (0x3030303030303030 >> (64 - shift)));
              q += n;
            }
          }
        }
      }
    }
#endif
    while (more(q) && Digit(*q, &d)) {
      m = m * 10 + d;
      ++q;
    }
    digits += q - frac_begin;
    exponent = -(q - frac_begin);
  }
  if (static_cast<unsigned long>(digits - 1) > 18) return nullptr;  // not 1..19 digits
  if (more(q) && (*q == 'e' || *q == 'E')) {
    const char* e = q + 1;
    const bool exp_negative = more(e) && *e == '-';
    if (more(e) && (*e == '-' || *e == '+')) ++e;
    const char* const exp_begin = e;
    long x = 0;
    while (more(e) && Digit(*e, &d) && e - exp_begin < 5) {
      x = x * 10 + static_cast<long>(d);
      ++e;
    }
    // No exponent digits (from_chars ends the number before the 'e'), or six or more.
    if (e == exp_begin || (more(e) && Digit(*e, &d))) return nullptr;
    exponent += exp_negative ? -x : x;
    q = e;
  }
  // m <= 2^53 and -22 <= exponent <= 22.
  if (m > (std::uint64_t{1} << 53) || static_cast<unsigned long>(exponent + 22) > 44) {
    return nullptr;
  }
  const double mantissa = static_cast<double>(m);  // exact: m <= 2^53
  const double v = exponent < 0 ? mantissa / kExactPow10[-exponent]
                                : mantissa * kExactPow10[exponent];  // one rounding
  *value = negative ? -v : v;
  return q;
}

/// The number at p (no leading blanks) by Clinger's fast path: its end, or nullptr when the text
/// is not of the plain form above (then *value is unchanged).
inline const char* ParsePlainDecimal(const char* p, const char* end, double* value) {
  return ParseDecimal<false>(p, end, value);
}

/// The same where a '\n' follows p in [p, end) (the reader's rows before the last line break).
inline const char* ParsePlainDecimalTerminated(const char* p, const char* end, double* value) {
  return ParseDecimal<true>(p, end, value);
}

}  // namespace sysid::internal

#endif  // SYSID_INTERNAL_CSV_SCAN_H_
