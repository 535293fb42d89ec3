#include "engine/mesh/mc_table.h"

// The whole table is generated in a constant expression: any broken
// invariant below (a crossing without exactly one segment in and one out, a
// loop with no valid fan apex, more triangles than kMcMaxTrianglesPerCube)
// stops the build instead of shipping a bad table.

namespace semfuse::engine {
namespace {

// An unreachable throw in a constant expression is a compile error naming
// the message; this is how the generator's checks fail the build.
constexpr void require(bool ok, const char* what) {
  if (!ok) throw what;
}

struct Int3 {
  int v[3];
};

constexpr Int3 corner_offset(int c) { return {{c & 1, (c >> 1) & 1, (c >> 2) & 1}}; }

constexpr int corner_index(const Int3& o) { return o.v[0] + 2 * o.v[1] + 4 * o.v[2]; }

// The two axes other than a, in increasing order.
constexpr int other_axis(int a, int which) {
  const int first = (a == 0) ? 1 : 0;
  const int second = (a == 2) ? 1 : 2;
  return which == 0 ? first : second;
}

constexpr Int3 edge_origin(int e) {
  const int a = e / 4, k = e % 4;
  Int3 o{{0, 0, 0}};
  o.v[other_axis(a, 0)] = k & 1;
  o.v[other_axis(a, 1)] = k >> 1;
  return o;
}

constexpr int edge_corner(int e, int end) {
  Int3 o = edge_origin(e);
  o.v[e / 4] += end;
  return corner_index(o);
}

// Twice the edge midpoint, so all geometry stays in integers.
constexpr Int3 edge_midpoint2(int e) {
  Int3 p = edge_origin(e);
  for (int i = 0; i < 3; ++i) p.v[i] *= 2;
  p.v[e / 4] += 1;
  return p;
}

// Face f in [0,6): normal axis f/2, at coordinate f%2 along it.
constexpr bool edge_on_face(int e, int f) {
  const int n = f / 2, s = f % 2;
  return e / 4 != n && edge_origin(e).v[n] == s;
}

constexpr bool edges_share_face(int e0, int e1) {
  for (int f = 0; f < 6; ++f)
    if (edge_on_face(e0, f) && edge_on_face(e1, f)) return true;
  return false;
}

constexpr bool inside(int config, int corner) { return (config >> corner) & 1; }

constexpr bool crosses(int config, int e) {
  return inside(config, edge_corner(e, 0)) != inside(config, edge_corner(e, 1));
}

constexpr bool edge_has_corner(int e, int c) { return edge_corner(e, 0) == c || edge_corner(e, 1) == c; }

// Segments from every face of a cube, as next[from_edge] = to_edge.
struct Segments {
  int next[12];
  int incoming[12];
};

// Orients the segment p -> q on face f so that the inside corner c lies to
// its right seen from outside the cube: ((q-p) x (c-p)) . outward_normal < 0.
// Loops then wind the way the triangle convention asks: with only corner 0
// inside, the segments run edge 0 -> 4 -> 8 -> 0, and (p4-p0) x (p8-p0) is
// (1,1,1), away from the inside corner. The rule looks at one face only and
// gives the two cubes sharing a face opposite directions, as a consistently
// oriented mesh needs.
constexpr void add_segment(Segments& s, int f, int p, int q, int c) {
  const Int3 a = edge_midpoint2(p), b = edge_midpoint2(q), ic = corner_offset(c);
  int d[3], w[3];
  for (int i = 0; i < 3; ++i) {
    d[i] = b.v[i] - a.v[i];
    w[i] = 2 * ic.v[i] - a.v[i];
  }
  const int cross[3] = {d[1] * w[2] - d[2] * w[1], d[2] * w[0] - d[0] * w[2], d[0] * w[1] - d[1] * w[0]};
  const int n = f / 2;
  const int along_normal = (f % 2 == 1) ? cross[n] : -cross[n];
  require(along_normal != 0, "degenerate face segment");
  if (along_normal > 0) {
    const int t = p;
    p = q;
    q = t;
  }
  require(s.next[p] == -1, "two segments leave one crossing");
  s.next[p] = q;
  s.incoming[q] += 1;
}

constexpr Segments face_segments(int config) {
  Segments s{};
  for (int e = 0; e < 12; ++e) {
    s.next[e] = -1;
    s.incoming[e] = 0;
  }
  for (int f = 0; f < 6; ++f) {
    int crossing[4] = {-1, -1, -1, -1};
    int count = 0;
    for (int e = 0; e < 12; ++e)
      if (edge_on_face(e, f) && crosses(config, e)) crossing[count++] = e;
    int face_inside[4] = {-1, -1, -1, -1};
    int inside_count = 0;
    for (int c = 0; c < 8; ++c)
      if (corner_offset(c).v[f / 2] == f % 2 && inside(config, c)) face_inside[inside_count++] = c;
    require(count == 0 || count == 2 || count == 4, "odd crossing count on a face");
    if (count == 2) {
      add_segment(s, f, crossing[0], crossing[1], face_inside[0]);
    } else if (count == 4) {
      // Ambiguous face: cut each inside corner off with its own segment.
      require(inside_count == 2, "ambiguous face without two inside corners");
      for (int i = 0; i < 2; ++i) {
        const int c = face_inside[i];
        int ends[2] = {-1, -1};
        int found = 0;
        for (int j = 0; j < 4; ++j)
          if (edge_has_corner(crossing[j], c)) ends[found++] = crossing[j];
        require(found == 2, "inside corner of an ambiguous face without two crossings");
        add_segment(s, f, ends[0], ends[1], c);
      }
    }
  }
  for (int e = 0; e < 12; ++e) {
    const bool x = crosses(config, e);
    require(x == (s.next[e] != -1), "crossing without exactly one outgoing segment");
    require((x ? 1 : 0) == s.incoming[e], "crossing without exactly one incoming segment");
  }
  return s;
}

// Triangles of one case with room for any count the cube allows (a loop of
// n crossings gives n - 2 triangles; there are at most 12 crossings).
struct RawCase {
  int triangle_count = 0;
  int edges[30] = {};
};

constexpr RawCase generate_case(int config) {
  const Segments s = face_segments(config);
  RawCase out{};
  bool visited[12] = {};
  for (int start = 0; start < 12; ++start) {
    if (s.next[start] == -1 || visited[start]) continue;
    int loop[12] = {};
    int n = 0;
    for (int e = start; !visited[e]; e = s.next[e]) {
      visited[e] = true;
      loop[n++] = e;
    }
    require(loop[0] == start && s.next[loop[n - 1]] == start, "segments do not close into a loop");
    require(n >= 3, "loop shorter than a triangle");
    // Fan apex: the first loop position whose diagonals all leave the cube's
    // faces, so no triangle edge other than a face segment lies on a face
    // (a diagonal on a face would lie flat against the neighbouring cube).
    int apex = -1;
    for (int a = 0; a < n && apex < 0; ++a) {
      bool ok = true;
      for (int i = 2; i <= n - 2; ++i)
        if (edges_share_face(loop[a], loop[(a + i) % n])) ok = false;
      if (ok) apex = a;
    }
    require(apex >= 0, "loop without a fan apex whose diagonals avoid the faces");
    for (int i = 1; i + 1 < n; ++i) {
      require(out.triangle_count < 10, "too many triangles");
      int* t = &out.edges[3 * out.triangle_count];
      t[0] = loop[apex];
      t[1] = loop[(apex + i) % n];
      t[2] = loop[(apex + i + 1) % n];
      out.triangle_count += 1;
    }
  }
  return out;
}

struct RawTable {
  RawCase cases[256];
  int max_triangles = 0;
};

constexpr RawTable generate_table() {
  RawTable table{};
  for (int config = 0; config < 256; ++config) {
    table.cases[config] = generate_case(config);
    if (table.cases[config].triangle_count > table.max_triangles)
      table.max_triangles = table.cases[config].triangle_count;
  }
  return table;
}

constexpr RawTable kRawTable = generate_table();
static_assert(kRawTable.max_triangles == kMcMaxTrianglesPerCube,
              "kMcMaxTrianglesPerCube must equal what the generator produces");

}  // namespace

const std::array<McEdge, 12>& mc_edges() {
  static const std::array<McEdge, 12> edges = [] {
    std::array<McEdge, 12> out{};
    for (int e = 0; e < 12; ++e) {
      const Int3 o = edge_origin(e);
      out[e] = McEdge{static_cast<uint8_t>(e / 4), static_cast<uint8_t>(o.v[0]), static_cast<uint8_t>(o.v[1]),
                      static_cast<uint8_t>(o.v[2])};
    }
    return out;
  }();
  return edges;
}

const std::array<McCase, 256>& mc_cases() {
  static const std::array<McCase, 256> cases = [] {
    std::array<McCase, 256> out{};
    for (int config = 0; config < 256; ++config) {
      const RawCase& raw = kRawTable.cases[config];
      McCase& c = out[config];
      c.triangle_count = static_cast<uint8_t>(raw.triangle_count);
      c.edges.fill(0xFF);
      for (int i = 0; i < 3 * raw.triangle_count; ++i) c.edges[i] = static_cast<uint8_t>(raw.edges[i]);
    }
    return out;
  }();
  return cases;
}

std::vector<int32_t> mc_table_for_gpu() {
  std::vector<int32_t> rows(256 * kMcGpuRowWidth, -1);
  const auto& cases = mc_cases();
  for (int config = 0; config < 256; ++config) {
    int32_t* row = &rows[config * kMcGpuRowWidth];
    row[0] = cases[config].triangle_count;
    for (int i = 0; i < 3 * cases[config].triangle_count; ++i) row[1 + i] = cases[config].edges[i];
  }
  return rows;
}

}  // namespace semfuse::engine
