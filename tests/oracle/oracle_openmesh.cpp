// oracle_openmesh -- an independent reference for srstream's Butterfly stencils.
//
//   oracle_openmesh IN.off|IN.obj N OUT.off
//
// Reads a triangle mesh, applies OpenMesh's ModifiedButterflyT (the modified
// Butterfly of Zorin, Schroeder, Sweldens 1996, with OpenMesh's boundary rules)
// N times and writes the result as OFF with %.17g coordinates. The reader is
// our own so that vertex order is exactly the file's: vertex i of the input is
// vertex i of the output (OpenMesh keeps old vertices and appends new ones).
//
//   oracle_openmesh --count IN.{off,obj,ply}
//
// Reads the file with OpenMesh's own readers (OpenMesh::IO::read_mesh) and
// prints "V F X Y Z" (vertex and face counts, the first vertex): the check
// that another library reads what srstream writes.
// Exit status: 0 success, 1 bad input or failure, 2 usage.
#include <OpenMesh/Core/IO/MeshIO.hh>
#include <OpenMesh/Core/Mesh/TriMesh_ArrayKernelT.hh>
#include <OpenMesh/Tools/Subdivider/Uniform/ModifiedButterFlyT.hh>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace {

struct Traits : public OpenMesh::DefaultTraits {
    typedef OpenMesh::Vec3d Point;  // subdivide in double, like srstream
    typedef OpenMesh::Vec3d Normal;
};
typedef OpenMesh::TriMesh_ArrayKernelT<Traits> Mesh;

struct Soup {
    std::vector<double> pos;     // 3 per vertex
    std::vector<long> tri;       // 3 per face, 0-based
};

bool ends_with(const std::string &s, const char *suf)
{
    size_t n = std::strlen(suf);
    if (s.size() < n) return false;
    for (size_t i = 0; i < n; i++)
        if (std::tolower((unsigned char)s[s.size() - n + i]) != suf[i]) return false;
    return true;
}

// Next whitespace-separated token of an OFF file, skipping '#' comments.
bool off_token(std::istream &in, std::string &tok)
{
    while (in >> tok) {
        if (tok[0] != '#') return true;
        std::string rest;
        std::getline(in, rest);
    }
    return false;
}

bool read_off(const char *path, Soup &s)
{
    std::ifstream in(path);
    std::string tok;
    if (!in || !off_token(in, tok) || tok != "OFF") {
        std::fprintf(stderr, "oracle_openmesh: %s: not an OFF file\n", path);
        return false;
    }
    long nv, nf, ne;
    std::string a, b, c;
    if (!off_token(in, a) || !off_token(in, b) || !off_token(in, c)) return false;
    nv = std::atol(a.c_str());
    nf = std::atol(b.c_str());
    ne = std::atol(c.c_str());
    (void)ne;
    if (nv <= 0 || nf <= 0 || nv > 100000000L || nf > 100000000L) {
        std::fprintf(stderr, "oracle_openmesh: %s: bad counts\n", path);
        return false;
    }
    s.pos.resize(3 * (size_t)nv);
    for (long i = 0; i < 3 * nv; i++) {
        if (!off_token(in, tok)) return false;
        s.pos[(size_t)i] = std::strtod(tok.c_str(), nullptr);
    }
    for (long f = 0; f < nf; f++) {
        if (!off_token(in, tok)) return false;
        if (std::atol(tok.c_str()) != 3) {
            std::fprintf(stderr, "oracle_openmesh: %s: face %ld is not a triangle\n", path, f);
            return false;
        }
        for (int k = 0; k < 3; k++) {
            if (!off_token(in, tok)) return false;
            s.tri.push_back(std::atol(tok.c_str()));
        }
    }
    return true;
}

// OBJ: "v x y z" and "f a b c" (a may be "a/t/n"; negative = relative).
bool read_obj(const char *path, Soup &s)
{
    std::ifstream in(path);
    if (!in) return false;
    std::string line;
    while (std::getline(in, line)) {
        std::istringstream ls(line);
        std::string key;
        if (!(ls >> key)) continue;
        if (key == "v") {
            double x, y, z;
            if (!(ls >> x >> y >> z)) return false;
            s.pos.push_back(x);
            s.pos.push_back(y);
            s.pos.push_back(z);
        } else if (key == "f") {
            std::vector<long> idx;
            std::string t;
            while (ls >> t) {
                long i = std::atol(t.c_str());
                long nv = (long)(s.pos.size() / 3);
                idx.push_back(i < 0 ? nv + i : i - 1);
            }
            if (idx.size() != 3) {
                std::fprintf(stderr, "oracle_openmesh: %s: a face is not a triangle\n", path);
                return false;
            }
            s.tri.insert(s.tri.end(), idx.begin(), idx.end());
        }
    }
    return !s.pos.empty() && !s.tri.empty();
}

bool build(const Soup &s, Mesh &m)
{
    long nv = (long)(s.pos.size() / 3);
    std::vector<Mesh::VertexHandle> vh;
    for (long i = 0; i < nv; i++)
        vh.push_back(m.add_vertex(Mesh::Point(s.pos[3 * i], s.pos[3 * i + 1], s.pos[3 * i + 2])));
    for (size_t f = 0; f < s.tri.size() / 3; f++) {
        long a = s.tri[3 * f], b = s.tri[3 * f + 1], c = s.tri[3 * f + 2];
        if (a < 0 || b < 0 || c < 0 || a >= nv || b >= nv || c >= nv) {
            std::fprintf(stderr, "oracle_openmesh: face %zu has an index out of range\n", f);
            return false;
        }
        if (!m.add_face(vh[a], vh[b], vh[c]).is_valid()) {
            std::fprintf(stderr, "oracle_openmesh: face %zu is non-manifold\n", f);
            return false;
        }
    }
    return true;
}

bool write_off(const char *path, const Mesh &m)
{
    FILE *f = std::fopen(path, "w");
    if (!f) return false;
    std::fprintf(f, "OFF\n%zu %zu 0\n", m.n_vertices(), m.n_faces());
    for (auto v : m.vertices()) {
        const Mesh::Point &p = m.point(v);
        std::fprintf(f, "%.17g %.17g %.17g\n", p[0], p[1], p[2]);
    }
    for (auto fh : m.faces()) {
        std::fprintf(f, "3");
        for (auto v : m.fv_range(fh)) std::fprintf(f, " %d", v.idx());
        std::fprintf(f, "\n");
    }
    return std::fclose(f) == 0;
}

}  // namespace

// OpenMesh's readers decide what they accept; an empty result is a failure.
static int count_mode(const char *path)
{
    Mesh m;
    if (!OpenMesh::IO::read_mesh(m, path) || m.n_vertices() == 0) {
        std::fprintf(stderr, "oracle_openmesh: OpenMesh cannot read %s\n", path);
        return 1;
    }
    Mesh::Point p = m.point(*m.vertices_begin());
    std::printf("%zu %zu %.17g %.17g %.17g\n", m.n_vertices(), m.n_faces(), p[0], p[1], p[2]);
    return 0;
}

int main(int argc, char **argv)
{
    if (argc == 3 && std::strcmp(argv[1], "--count") == 0) return count_mode(argv[2]);
    if (argc != 4) {
        std::fprintf(stderr, "usage: oracle_openmesh IN.off|IN.obj N OUT.off | --count IN\n");
        return 2;
    }
    char *end;
    long n = std::strtol(argv[2], &end, 10);
    if (*end || n < 0 || n > 12) {
        std::fprintf(stderr, "oracle_openmesh: N must be 0..12\n");
        return 2;
    }
    Soup s;
    std::string in = argv[1];
    bool ok = ends_with(in, ".obj") ? read_obj(argv[1], s) : read_off(argv[1], s);
    if (!ok) {
        std::fprintf(stderr, "oracle_openmesh: cannot read %s\n", argv[1]);
        return 1;
    }
    Mesh m;
    if (!build(s, m)) return 1;
    OpenMesh::Subdivider::Uniform::ModifiedButterflyT<Mesh> bfly;
    if (!bfly(m, (size_t)n)) {
        std::fprintf(stderr, "oracle_openmesh: subdivision failed\n");
        return 1;
    }
    if (!write_off(argv[3], m)) {
        std::fprintf(stderr, "oracle_openmesh: cannot write %s\n", argv[3]);
        return 1;
    }
    return 0;
}
