// The kernel generator (docs/dynamics.md, "Compiled kernels"): the link-chain algorithms of eq. (3),
// (6), (8) traced on symbols into one expression graph, folded and shared, then written as C++.
#include "psmc/dynamics/codegen.hpp"

#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <map>
#include <tuple>
#include <unordered_map>
#include <vector>

#include "psmc/dynamics/compiled_kernels.hpp"
#include "psmc/errors.hpp"

namespace psmc {

namespace {

// ----- the expression graph ------------------------------------------------------------------

enum class Op : std::uint8_t { Const, Param, In, Add, Sub, Mul, Div, Neg, Sqrt };
// the kernels' input arrays, in the order of their arguments
enum Array : int { kCos = 0, kSin = 1, kDq = 2, kTau = 3 };
constexpr const char* kArrayName[] = {"c", "s", "dq", "tau"};

struct Node {
  Op op = Op::Const;
  int a = -1, b = -1;       // operands
  double v = 0.0;           // Const: the value
  int index = 0;            // Param: the parameter; In: array * 64 + element
  bool param_only = false;  // depends on the parameters alone (goes to P)
};

// Nodes are created after their operands (the vector is in topological order) and each distinct
// (op, operands) exists once. The rules below are exact in IEEE arithmetic for finite values:
// x + 0, x · 1, x · (−1) = −x, x − (−y) = x + y, constants folded as the run time would.
class Graph {
 public:
  std::vector<Node> nodes;

  int constant(double v) { return make(Op::Const, -1, -1, v == 0.0 ? 0.0 : v, 0); }
  int param(int index, char cls) {
    if (cls == '0') return constant(0.0);
    if (cls == '1') return constant(1.0);
    if (cls == 'm') return constant(-1.0);
    return make(Op::Param, -1, -1, 0.0, index);
  }
  int input(Array array, int i) { return make(Op::In, -1, -1, 0.0, array * 64 + i); }

  bool is(int n, double v) const { return nodes[n].op == Op::Const && nodes[n].v == v; }
  bool is_const(int n) const { return nodes[n].op == Op::Const; }
  bool is_neg(int n) const { return nodes[n].op == Op::Neg; }

  int neg(int a) {
    if (is_const(a)) return constant(-nodes[a].v);
    if (is_neg(a)) return nodes[a].a;
    return make(Op::Neg, a, -1, 0.0, 0);
  }
  int add(int a, int b) {
    if (is(a, 0.0)) return b;
    if (is(b, 0.0)) return a;
    if (is_const(a) && is_const(b)) return constant(nodes[a].v + nodes[b].v);
    if (is_neg(b)) return sub(a, nodes[b].a);
    if (is_neg(a)) return sub(b, nodes[a].a);
    return a < b ? make(Op::Add, a, b, 0.0, 0) : make(Op::Add, b, a, 0.0, 0);
  }
  int sub(int a, int b) {
    if (is(b, 0.0)) return a;
    if (is(a, 0.0)) return neg(b);
    if (is_const(a) && is_const(b)) return constant(nodes[a].v - nodes[b].v);
    if (is_neg(b)) return add(a, nodes[b].a);
    if (is_neg(a)) return neg(add(nodes[a].a, b));
    return make(Op::Sub, a, b, 0.0, 0);
  }
  int mul(int a, int b) {
    if (is(a, 0.0) || is(b, 0.0)) return constant(0.0);
    if (is(a, 1.0)) return b;
    if (is(b, 1.0)) return a;
    if (is(a, -1.0)) return neg(b);
    if (is(b, -1.0)) return neg(a);
    if (is_const(a) && is_const(b)) return constant(nodes[a].v * nodes[b].v);
    if (is_neg(a) && is_neg(b)) return mul(nodes[a].a, nodes[b].a);
    if (is_neg(a)) return neg(mul(nodes[a].a, b));
    if (is_neg(b)) return neg(mul(a, nodes[b].a));
    return a < b ? make(Op::Mul, a, b, 0.0, 0) : make(Op::Mul, b, a, 0.0, 0);
  }
  int div(int a, int b) {
    if (is(b, 1.0)) return a;
    if (is(a, 0.0)) return constant(0.0);
    if (is_const(a) && is_const(b)) return constant(nodes[a].v / nodes[b].v);
    return make(Op::Div, a, b, 0.0, 0);
  }
  int sqrt(int a) {
    if (is_const(a)) return constant(std::sqrt(nodes[a].v));
    return make(Op::Sqrt, a, -1, 0.0, 0);
  }

 private:
  using Key = std::tuple<int, int, int, std::uint64_t, int>;
  std::map<Key, int> memo_;

  int make(Op op, int a, int b, double v, int index) {
    std::uint64_t bits = 0;
    std::memcpy(&bits, &v, sizeof bits);
    const Key key{static_cast<int>(op), a, b, bits, index};
    if (const auto it = memo_.find(key); it != memo_.end()) return it->second;
    Node n{op, a, b, v, index, false};
    n.param_only = op == Op::Const || op == Op::Param ||
                   (op != Op::In && (a < 0 || nodes[a].param_only) && (b < 0 || nodes[b].param_only));
    nodes.push_back(n);
    const int id = static_cast<int>(nodes.size()) - 1;
    memo_.emplace(key, id);
    return id;
  }
};

// A symbol: a node of the one graph being traced (the generator is single-threaded per call).
thread_local Graph* graph = nullptr;

struct S {
  int id = 0;
};
S num(double v) { return {graph->constant(v)}; }
S operator+(S a, S b) { return {graph->add(a.id, b.id)}; }
S operator-(S a, S b) { return {graph->sub(a.id, b.id)}; }
S operator*(S a, S b) { return {graph->mul(a.id, b.id)}; }
S operator/(S a, S b) { return {graph->div(a.id, b.id)}; }
S operator-(S a) { return {graph->neg(a.id)}; }
S sqrt(S a) { return {graph->sqrt(a.id)}; }
S& operator+=(S& a, S b) { return a = a + b; }

using V3 = std::array<S, 3>;
using M3 = std::array<V3, 3>;  // rows

V3 zero3() { return {num(0), num(0), num(0)}; }
V3 operator+(const V3& a, const V3& b) { return {a[0] + b[0], a[1] + b[1], a[2] + b[2]}; }
V3 operator*(S s, const V3& a) { return {s * a[0], s * a[1], s * a[2]}; }
V3 operator-(const V3& a) { return {-a[0], -a[1], -a[2]}; }
S dot(const V3& a, const V3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
V3 cross(const V3& a, const V3& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
V3 mul(const M3& R, const V3& v) { return {dot(R[0], v), dot(R[1], v), dot(R[2], v)}; }
V3 mul_t(const M3& R, const V3& v) {  // Rᵀ v
  return {R[0][0] * v[0] + R[1][0] * v[1] + R[2][0] * v[2], R[0][1] * v[0] + R[1][1] * v[1] + R[2][1] * v[2],
          R[0][2] * v[0] + R[1][2] * v[1] + R[2][2] * v[2]};
}
M3 mul(const M3& A, const M3& B) {
  M3 C;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) C[r][c] = A[r][0] * B[0][c] + A[r][1] * B[1][c] + A[r][2] * B[2][c];
  return C;
}
// R S Rᵀ for a symmetric S, the upper triangle computed and mirrored [3×3]
M3 rotate_symmetric(const M3& R, const M3& S_) {
  const M3 T = mul(R, S_);
  M3 out;
  for (int r = 0; r < 3; ++r)
    for (int c = r; c < 3; ++c) out[r][c] = out[c][r] = T[r][0] * R[c][0] + T[r][1] * R[c][1] + T[r][2] * R[c][2];
  return out;
}

// ----- the chain on symbols ------------------------------------------------------------------

struct SymLink {
  M3 R;         // parent body → body i: R0_i · Rot(s_i, a_i), a_i = ±q_i
  V3 p0, axis;  // joint origin in the parent [m], unit axis
  S m;          // mass [kg]
  V3 h;         // first moment m c [kg m]
  M3 I_o;       // inertia about the body origin [kg m²]
};

struct SymChain {
  int k = 0;
  std::vector<SymLink> links;
  V3 g0;
  std::vector<int> axis_index;
  std::vector<double> axis_sign;
};

SymChain trace_chain(const Model& model, const std::string& structure) {
  SymChain ch;
  ch.k = model.k;
  int next = 0;
  // the parameters in kernel_parameters order; exact 0, 1, −1 become constants
  auto p = [&]() {
    const int i = next++;
    return S{graph->param(i, structure[static_cast<std::size_t>(i)])};
  };
  for (int i = 0; i < model.k; ++i) {
    const Link& L = model.links[static_cast<std::size_t>(i)];
    SymLink sl;
    M3 R0;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) R0[r][c] = p();
    for (int c = 0; c < 3; ++c) sl.p0[c] = p();
    for (int c = 0; c < 3; ++c) sl.axis[c] = p();
    sl.m = p();
    V3 com;
    for (int c = 0; c < 3; ++c) com[c] = p();
    M3 Ic;
    Ic[0][0] = p();
    Ic[0][1] = Ic[1][0] = p();
    Ic[0][2] = Ic[2][0] = p();
    Ic[1][1] = p();
    Ic[1][2] = Ic[2][1] = p();
    Ic[2][2] = p();
    // the coordinate axis a and its sign: the joint turns by a_i = sign · q_i about +e_a
    int a = 0;
    for (int c = 0; c < 3; ++c)
      if (L.axis[c] != 0.0) a = c;
    ch.axis_index.push_back(a);
    ch.axis_sign.push_back(L.axis[a] > 0.0 ? 1.0 : -1.0);
    const S cq{graph->input(kCos, i)}, sq{graph->input(kSin, i)};
    const int u = (a + 1) % 3, w = (a + 2) % 3;
    M3 Rq;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) Rq[r][c] = num(r == c ? 1.0 : 0.0);
    Rq[u][u] = cq;
    Rq[u][w] = -sq;
    Rq[w][u] = sq;
    Rq[w][w] = cq;
    sl.R = mul(R0, Rq);
    // h = m c; I_o = I_c + m (|c|² 1 − c cᵀ) (parallel axis)
    sl.h = sl.m * com;
    const S mc2 = sl.m * dot(com, com);
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) sl.I_o[r][c] = Ic[r][c] - sl.h[r] * com[c] + (r == c ? mc2 : num(0));
    ch.links.push_back(sl);
  }
  for (int c = 0; c < 3; ++c) ch.g0[c] = p();
  return ch;
}

// RNEA with q̈ = 0 in body coordinates about each body's origin (Luh–Walker–Paul, spatial inertia
// (m, h, I_o)): c(q, q̇) + g(q); with dq all zero it is g(q) (eq. 6).
std::vector<S> rnea_nle(const SymChain& ch, const std::vector<S>& dq) {
  const int k = ch.k;
  std::vector<V3> w(k), dw(k), a(k), f(k), n(k);
  V3 w_p = zero3(), dw_p = zero3(), a_p = -ch.g0;
  for (int i = 0; i < k; ++i) {
    const SymLink& L = ch.links[static_cast<std::size_t>(i)];
    const V3 sdq = dq[i] * L.axis;
    a[i] = mul_t(L.R, a_p + cross(dw_p, L.p0) + cross(w_p, cross(w_p, L.p0)));
    w[i] = mul_t(L.R, w_p) + sdq;
    dw[i] = mul_t(L.R, dw_p) + cross(w[i], sdq);
    w_p = w[i];
    dw_p = dw[i];
    a_p = a[i];
  }
  std::vector<S> tau(k);
  for (int i = k - 1; i >= 0; --i) {
    const SymLink& L = ch.links[static_cast<std::size_t>(i)];
    // f = m a + ω̇ × h + ω × (ω × h), n = I_o ω̇ + ω × (I_o ω) + h × a (about the body origin)
    f[i] = L.m * a[i] + cross(dw[i], L.h) + cross(w[i], cross(w[i], L.h));
    n[i] = mul(L.I_o, dw[i]) + cross(w[i], mul(L.I_o, w[i])) + cross(L.h, a[i]);
    if (i + 1 < k) {
      const SymLink& C = ch.links[static_cast<std::size_t>(i + 1)];
      const V3 fc = mul(C.R, f[i + 1]);
      f[i] = f[i] + fc;
      n[i] = n[i] + mul(C.R, n[i + 1]) + cross(C.p0, fc);
    }
    tau[i] = dot(L.axis, n[i]);
  }
  return tau;
}

// CRBA: M(q) [k×k] by composite bodies (eq. 3), rows of S.
std::vector<std::vector<S>> crba(const SymChain& ch) {
  const int k = ch.k;
  std::vector<S> mc(k);
  std::vector<V3> hc(k);
  std::vector<M3> Ic(k);
  for (int i = k - 1; i >= 0; --i) {
    const SymLink& L = ch.links[static_cast<std::size_t>(i)];
    mc[i] = L.m;
    hc[i] = L.h;
    Ic[i] = L.I_o;
    if (i + 1 < k) {
      const SymLink& C = ch.links[static_cast<std::size_t>(i + 1)];
      // child composite rotated, then shifted from its origin p to this one:
      // I += R I Rᵀ + m(|p|² 1 − p pᵀ) + 2(p·h) 1 − h pᵀ − p hᵀ
      const V3& p = C.p0;
      const S m = mc[i + 1];
      const V3 h = mul(C.R, hc[i + 1]);
      const M3 Ip = rotate_symmetric(C.R, Ic[i + 1]);
      const S diag = m * dot(p, p) + num(2.0) * dot(p, h);
      for (int r = 0; r < 3; ++r)
        for (int c = r; c < 3; ++c) {
          S v = Ip[r][c] - (m * p[r] * p[c] + h[r] * p[c] + p[r] * h[c]);
          if (r == c) v += diag;
          Ic[i][r][c] = Ic[i][c][r] = Ic[i][r][c] + v;
        }
      mc[i] = mc[i] + m;
      hc[i] = hc[i] + h + m * p;
    }
  }
  std::vector<std::vector<S>> M(k, std::vector<S>(k));
  for (int i = 0; i < k; ++i) {
    const V3& s = ch.links[static_cast<std::size_t>(i)].axis;
    V3 f = cross(s, hc[i]);
    V3 n = mul(Ic[i], s);
    M[i][i] = dot(s, n);
    for (int j = i - 1; j >= 0; --j) {
      const SymLink& C = ch.links[static_cast<std::size_t>(j + 1)];
      f = mul(C.R, f);
      n = mul(C.R, n) + cross(C.p0, f);
      M[i][j] = M[j][i] = dot(ch.links[static_cast<std::size_t>(j)].axis, n);
    }
  }
  return M;
}

// x = M⁻¹ b by the Cholesky factor M = L Lᵀ, with the reciprocals of L's diagonal
std::vector<S> cholesky_solve(const std::vector<std::vector<S>>& M, const std::vector<S>& b) {
  const int k = static_cast<int>(b.size());
  std::vector<std::vector<S>> L(k, std::vector<S>(k, num(0)));
  std::vector<S> rinv(k);
  for (int j = 0; j < k; ++j) {
    S d = M[j][j];
    for (int c = 0; c < j; ++c) d = d - L[j][c] * L[j][c];
    rinv[j] = num(1.0) / sqrt(d);
    for (int i = j + 1; i < k; ++i) {
      S v = M[i][j];
      for (int c = 0; c < j; ++c) v = v - L[i][c] * L[j][c];
      L[i][j] = v * rinv[j];
    }
  }
  std::vector<S> y(k), x(k);
  for (int i = 0; i < k; ++i) {
    S v = b[i];
    for (int c = 0; c < i; ++c) v = v - L[i][c] * y[c];
    y[i] = v * rinv[i];
  }
  for (int i = k - 1; i >= 0; --i) {
    S v = y[i];
    for (int c = i + 1; c < k; ++c) v = v - L[c][i] * x[c];
    x[i] = v * rinv[i];
  }
  return x;
}

// ∂node/∂q_j: c_j = cos(σ q_j), s_j = sin(σ q_j) give ∂c_j = −σ s_j, ∂s_j = σ c_j (σ = ±1)
int derivative(Graph& g, int node, int j, double sign, std::unordered_map<int, int>& memo) {
  if (const auto it = memo.find(node); it != memo.end()) return it->second;
  const Node n = g.nodes[static_cast<std::size_t>(node)];
  int d = 0;
  switch (n.op) {
    case Op::Const:
    case Op::Param: d = g.constant(0.0); break;
    case Op::In:
      if (n.index == kCos * 64 + j) d = sign > 0 ? g.neg(g.input(kSin, j)) : g.input(kSin, j);
      else if (n.index == kSin * 64 + j) d = sign > 0 ? g.input(kCos, j) : g.neg(g.input(kCos, j));
      else d = g.constant(0.0);
      break;
    case Op::Add: d = g.add(derivative(g, n.a, j, sign, memo), derivative(g, n.b, j, sign, memo)); break;
    case Op::Sub: d = g.sub(derivative(g, n.a, j, sign, memo), derivative(g, n.b, j, sign, memo)); break;
    case Op::Neg: d = g.neg(derivative(g, n.a, j, sign, memo)); break;
    case Op::Mul: {
      const int da = derivative(g, n.a, j, sign, memo), db = derivative(g, n.b, j, sign, memo);
      d = g.add(g.mul(da, n.b), g.mul(n.a, db));
      break;
    }
    case Op::Div:
    case Op::Sqrt: throw Error("codegen: no derivative of ÷ or √ is needed for ∂g/∂q");
  }
  memo.emplace(node, d);
  return d;
}

// ----- writing C++ ---------------------------------------------------------------------------

std::string literal(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  std::string s = buf;
  if (s.find_first_of(".e") == std::string::npos) s += ".0";
  return v < 0 ? "(" + s + ")" : s;
}

bool is_operation(Op op) { return op == Op::Add || op == Op::Sub || op == Op::Mul || op == Op::Div || op == Op::Sqrt; }

// A hash of each node's expression (commutative operands in either order hash alike): the order
// the writer follows, which must not depend on the order the C++ compiler evaluated the tracing
// code's operands in (that order gives the node numbers, and it differs between GCC and Clang).
std::vector<std::uint64_t> structural_hashes(const Graph& g) {
  const auto mix = [](std::uint64_t x) {
    x += 0x9e3779b97f4a7c15ULL;
    x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
    x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
    return x ^ (x >> 31);
  };
  std::vector<std::uint64_t> h(g.nodes.size());
  for (std::size_t n = 0; n < g.nodes.size(); ++n) {
    const Node& nd = g.nodes[n];
    std::uint64_t bits = 0;
    std::memcpy(&bits, &nd.v, sizeof bits);
    std::uint64_t ha = nd.a >= 0 ? h[static_cast<std::size_t>(nd.a)] : 0, hb = nd.b >= 0 ? h[static_cast<std::size_t>(nd.b)] : 0;
    if ((nd.op == Op::Add || nd.op == Op::Mul) && ha > hb) std::swap(ha, hb);
    h[n] = mix(mix(mix(static_cast<std::uint64_t>(nd.op) ^ mix(bits) ^ mix(static_cast<std::uint64_t>(nd.index) + 7)) ^ ha) ^ hb);
  }
  return h;
}

// Writes kernels in a canonical order: each output's expression depth first, operands before the
// node (a commutative node's operands by their hash), temporaries numbered as they are written.
class Writer {
 public:
  explicit Writer(Graph& g) : g_(g), hash_(structural_hashes(g)) {}

  // The body of a kernel: outputs (slot, node); returns its operation count.
  int kernel(std::string& out, const std::string& name, const std::vector<std::pair<int, int>>& outputs) {
    names_.clear();
    count_ = 0;
    uses_P_ = false;
    for (bool& u : used_) u = false;
    std::string body;
    int ops = 0;
    for (const auto& o : outputs) emit(o.second, false, body, ops);
    for (const auto& [slot, n] : outputs) {
      // a structural constant (a zero of M or ∂g/∂q) as a value of T
      const std::string v = g_.nodes[n].op == Op::Const ? "kernel_constant<T>(" + literal(g_.nodes[n].v) + ")" : name_of(n, false);
      body += "    out[" + std::to_string(slot) + "] = " + v + ";\n";
    }
    out += "  static void " + name + "(const T* " + std::string(uses_P_ ? "P" : "/*P*/");
    for (int a = 0; a < 4; ++a)
      out += std::string(", const T* ") + (used_[a] ? kArrayName[a] : std::string("/*") + kArrayName[a] + "*/");
    out += ", T* out) {\n" + body + "  }\n\n";
    return ops;
  }

  // derive(p, P): every derived parameter the kernels used, from the raw parameters p
  int derive(std::string& out) {
    names_.clear();
    count_ = 0;
    std::string body;
    int ops = 0;
    for (const int n : order_) emit(n, true, body, ops);
    for (std::size_t j = 0; j < order_.size(); ++j)
      body += "    P[" + std::to_string(j) + "] = " + name_of(order_[j], true) + ";\n";
    out += "  static void derive(const double* " + std::string(order_.empty() ? "/*p*/" : "p") + ", double* " +
           (order_.empty() ? "/*P*/" : "P") + ") {\n" + body + "  }\n\n";
    return ops;
  }

  int derived_count() const { return static_cast<int>(order_.size()); }

 private:
  Graph& g_;
  std::vector<std::uint64_t> hash_;
  std::map<int, int> derived_;  // node → j of P[j], numbered on first use
  std::vector<int> order_;      // the nodes of P[0], P[1], …
  std::map<int, std::string> names_;  // node → temporary of the function being written
  int count_ = 0;
  bool uses_P_ = false;
  bool used_[4] = {false, false, false, false};

  // a commutative node's operands by their hash, others as they are
  std::pair<int, int> operands(const Node& nd) const {
    if ((nd.op == Op::Add || nd.op == Op::Mul) && hash_[static_cast<std::size_t>(nd.a)] > hash_[static_cast<std::size_t>(nd.b)])
      return {nd.b, nd.a};
    return {nd.a, nd.b};
  }

  // writes node n (after its operands) unless it is a leaf or already written; in derive, the
  // parameter-only nodes; in a kernel, the others (a parameter-only node is read from P)
  void emit(int n, bool in_derive, std::string& body, int& ops) {
    const Node& nd = g_.nodes[static_cast<std::size_t>(n)];
    if (nd.op == Op::Const || names_.count(n)) return;
    if (nd.op == Op::In) {
      used_[nd.index / 64] = true;
      return;
    }
    if (in_derive ? nd.op == Op::Param : nd.param_only) return;
    const auto [first, second] = operands(nd);
    if (first >= 0) emit(first, in_derive, body, ops);
    if (second >= 0) emit(second, in_derive, body, ops);
    const std::string name = (in_derive ? "d" : "t") + std::to_string(count_++);
    body += std::string("    const ") + (in_derive ? "double " : "T ") + name + " = " + expression(nd, in_derive) + ";\n";
    names_.emplace(n, name);
    ops += is_operation(nd.op);
  }

  // "P[j]" for a parameter-only node used at run time
  std::string derived(int n) {
    auto it = derived_.find(n);
    if (it == derived_.end()) {
      it = derived_.emplace(n, static_cast<int>(order_.size())).first;
      order_.push_back(n);
    }
    return "P[" + std::to_string(it->second) + "]";
  }

  // an operand: a constant, an input, P[j] (run time) or p[i] (derive), or a temporary
  std::string name_of(int n, bool in_derive) {
    const Node& nd = g_.nodes[static_cast<std::size_t>(n)];
    if (nd.op == Op::Const) return literal(nd.v);
    if (nd.op == Op::In) return std::string(kArrayName[nd.index / 64]) + "[" + std::to_string(nd.index % 64) + "]";
    if (in_derive && nd.op == Op::Param) return "p[" + std::to_string(nd.index) + "]";
    if (!in_derive && nd.param_only) {
      uses_P_ = true;
      return derived(n);
    }
    return names_.at(n);
  }

  std::string expression(const Node& nd, bool in_derive) {
    const auto [first, second] = operands(nd);
    const std::string a = first >= 0 ? name_of(first, in_derive) : "", b = second >= 0 ? name_of(second, in_derive) : "";
    switch (nd.op) {
      case Op::Add: return a + " + " + b;
      case Op::Sub: return a + " - " + b;
      case Op::Mul: return a + " * " + b;
      case Op::Div: return a + " / " + b;
      case Op::Neg: return "-" + a;
      case Op::Sqrt: return (in_derive ? "std::sqrt(" : "kernel_sqrt(") + a + ")";
      default: return a;
    }
  }
};

// The four quantities traced on symbols: the graph and each output's node, as (slot, node) with
// the slots of the kernels' out arrays (M and ∂g/∂q column-major).
struct Traced {
  Graph g;
  std::string structure;
  std::vector<std::pair<int, int>> fd, M, grav, dg;
};

void trace(const Model& model, Traced& t) {
  if (const std::string why = compiled_kernels_unsupported(model); !why.empty())
    throw InputError(model.source, "codegen", "cannot compile kernels for this robot: " + why);
  const int k = model.k;
  t.structure = kernel_structure(model);
  Graph& g = t.g;
  graph = &g;
  struct Reset {
    ~Reset() { graph = nullptr; }
  } reset;
  const SymChain ch = trace_chain(model, t.structure);
  std::vector<S> dq(k), tau(k), zero(k, num(0));
  for (int i = 0; i < k; ++i) {
    dq[i] = S{g.input(kDq, i)};
    tau[i] = S{g.input(kTau, i)};
  }
  // forward dynamics: q̈ = M⁻¹ (τ − (c + g))   (eq. 3)
  const std::vector<S> nle = rnea_nle(ch, dq);
  const std::vector<std::vector<S>> M = crba(ch);
  std::vector<S> rhs(k);
  for (int i = 0; i < k; ++i) rhs[i] = tau[i] - nle[i];
  const std::vector<S> ddq = cholesky_solve(M, rhs);
  // g(q) (eq. 6) and its Jacobian (eq. 8), symmetric: the upper triangle by differentiation
  const std::vector<S> grav = rnea_nle(ch, zero);
  for (int i = 0; i < k; ++i) t.fd.emplace_back(i, ddq[i].id);
  for (int j = 0; j < k; ++j)
    for (int i = 0; i < k; ++i) t.M.emplace_back(i + k * j, M[i][j].id);
  for (int i = 0; i < k; ++i) t.grav.emplace_back(i, grav[i].id);
  std::vector<std::vector<int>> dg(k, std::vector<int>(k));
  for (int l = 0; l < k; ++l) {
    std::unordered_map<int, int> memo;
    for (int i = 0; i <= l; ++i) dg[i][l] = dg[l][i] = derivative(g, grav[i].id, l, ch.axis_sign[l], memo);
  }
  for (int l = 0; l < k; ++l)
    for (int i = 0; i < k; ++i) t.dg.emplace_back(i + k * l, dg[i][l]);
}

}  // namespace

GeneratedKernels generate_kernels(const Model& model, const std::string& symbol) {
  const int k = model.k;
  Traced t;
  trace(model, t);
  Graph& g = t.g;
  const std::string& structure = t.structure;
  const auto &out_fd = t.fd, &out_M = t.M, &out_g = t.grav, &out_dg = t.dg;
  GeneratedKernels gen;
  Writer w(g);
  std::string kernels;
  gen.ops.forward_dynamics = w.kernel(kernels, "forward_dynamics", out_fd);
  gen.ops.mass = w.kernel(kernels, "mass", out_M);
  gen.ops.gravity = w.kernel(kernels, "gravity", out_g);
  gen.ops.gravity_jacobian = w.kernel(kernels, "gravity_jacobian", out_dg);
  std::string derive;
  gen.ops.derive = w.derive(derive);
  gen.derived = w.derived_count();

  std::string& s = gen.source;
  s += "// Compiled kernels of the robot '" + model.name + "' (k = " + std::to_string(k) +
       "), written by `psmc codegen` (src/dynamics/codegen.cpp):\n";
  s += "// do not edit; regenerate with `psmc codegen --urdf <urdf> --actuators <yaml> --symbol " + symbol +
       " --out src/dynamics/compiled/" + symbol + ".inc`.\n";
  s += "// Every model with the structure below uses them (docs/dynamics.md, \"Compiled kernels\").\n";
  s += "// Operations per call: q̈ " + std::to_string(gen.ops.forward_dynamics) + ", M(q) " +
       std::to_string(gen.ops.mass) + ", g(q) " + std::to_string(gen.ops.gravity) + ", ∂g/∂q " +
       std::to_string(gen.ops.gravity_jacobian) + "; " + std::to_string(gen.derived) +
       " derived parameters (" + std::to_string(gen.ops.derive) + " operations, once per Data).\n";
  s += "// Included (src/dynamics/compiled/robots.inc) with T = double by src/dynamics/compiled_kernels.cpp\n";
  s += "// and with T = a SIMD vector of lanes by src/sim/lanes/lane_kernel.inc; the includer declares\n";
  s += "// kernel_sqrt(T) and kernel_constant<T>(double). No #include: it is read inside a namespace.\n";
  s += "template <class T>\nstruct " + symbol + " {\n";
  s += "  static constexpr const char* robot = \"" + model.name + "\";\n";
  s += "  static constexpr int k = " + std::to_string(k) + ";\n";
  s += "  static constexpr int derived = " + std::to_string(gen.derived) + ";\n";
  s += "  static constexpr const char* structure =\n      \"" + structure + "\";\n\n";
  // the last kernel without its blank line
  if (kernels.size() >= 2 && kernels.compare(kernels.size() - 2, 2, "\n\n") == 0) kernels.pop_back();
  s += derive + kernels;
  s += "};\n";
  return gen;
}

KernelValues evaluate_generated(const Model& model, const VecRef& q, const VecRef& dq, const VecRef& tau) {
  const int k = model.k;
  Traced t;
  trace(model, t);
  const std::vector<double> p = kernel_parameters(model);
  // the inputs as the kernels get them: cos, sin of a_i = σ_i q_i
  std::vector<double> in[4];
  for (int i = 0; i < k; ++i) {
    const Link& L = model.links[static_cast<std::size_t>(i)];
    const double a = (L.axis.x() + L.axis.y() + L.axis.z()) * q[i];  // σ_i q_i (one non-zero ±1)
    in[kCos].push_back(std::cos(a));
    in[kSin].push_back(std::sin(a));
    in[kDq].push_back(dq[i]);
    in[kTau].push_back(tau[i]);
  }
  // every node in creation order (operands first), in the generated code's operations
  std::vector<double> v(t.g.nodes.size());
  for (std::size_t n = 0; n < v.size(); ++n) {
    const Node& nd = t.g.nodes[n];
    const double a = nd.a >= 0 ? v[static_cast<std::size_t>(nd.a)] : 0.0;
    const double b = nd.b >= 0 ? v[static_cast<std::size_t>(nd.b)] : 0.0;
    switch (nd.op) {
      case Op::Const: v[n] = nd.v; break;
      case Op::Param: v[n] = p[static_cast<std::size_t>(nd.index)]; break;
      case Op::In: v[n] = in[nd.index / 64][static_cast<std::size_t>(nd.index % 64)]; break;
      case Op::Add: v[n] = a + b; break;
      case Op::Sub: v[n] = a - b; break;
      case Op::Mul: v[n] = a * b; break;
      case Op::Div: v[n] = a / b; break;
      case Op::Neg: v[n] = -a; break;
      case Op::Sqrt: v[n] = std::sqrt(a); break;
    }
  }
  KernelValues out{Eigen::VectorXd(k), Eigen::MatrixXd(k, k), Eigen::VectorXd(k), Eigen::MatrixXd(k, k)};
  for (const auto& [slot, n] : t.fd) out.ddq[slot] = v[static_cast<std::size_t>(n)];
  for (const auto& [slot, n] : t.M) out.M.data()[slot] = v[static_cast<std::size_t>(n)];
  for (const auto& [slot, n] : t.grav) out.g[slot] = v[static_cast<std::size_t>(n)];
  for (const auto& [slot, n] : t.dg) out.dgdq.data()[slot] = v[static_cast<std::size_t>(n)];
  return out;
}

}  // namespace psmc
