#include "tessera/render/scene_data.hpp"

#include <vtkAlgorithm.h>
#include <vtkCellArray.h>
#include <vtkCellArrayIterator.h>
#include <vtkDataArray.h>
#include <vtkExecutive.h>
#include <vtkImageReader2.h>
#include <vtkMetaImageReader.h>
#include <vtkNIFTIImageReader.h>
#include <vtkOBJReader.h>
#include <vtkPLYReader.h>
#include <vtkPlaneSource.h>
#include <vtkPointData.h>
#include <vtkPoints.h>
#include <vtkPolyDataNormals.h>
#include <vtkQuadricClustering.h>
#include <vtkSTLReader.h>
#include <vtkSphereSource.h>
#include <vtkTriangleFilter.h>
#include <vtkUnsignedCharArray.h>
#include <vtkXMLImageDataReader.h>
#include <vtkXMLPolyDataReader.h>
#include <zlib.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "scene_data_impl.hpp"
#include "tessera/render/mesh_partition.hpp"

namespace tessera::render {
namespace {

// Culling pieces: enough that a quarter tile drops most of a mesh, few
// enough that per-prop overhead stays small next to the triangles.
constexpr std::size_t pieces_per_mesh = 64;
// A coarse mesh's pieces hold at least this many triangles. Each piece is
// a draw call of its own, about 0.4 ms on llvmpipe whatever its size (a
// 21k-triangle mesh drew in 40 ms as 64 pieces, 16 ms as 8), and a
// triangle about 0.5 µs: pieces of 8192 triangles spend a tenth of their
// time on the call. Culling saves less than that on a mesh so small.
constexpr std::size_t min_coarse_piece = 8192;

bool ends_with(const std::string& s, std::string_view suffix) {
    return s.size() >= suffix.size() &&
           s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

std::string lower(std::string s) {
    std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::tolower(c); });
    return s;
}

std::string gunzip(const std::filesystem::path& file) {
    gzFile in = gzopen(file.c_str(), "rb");
    if (!in) throw SceneError(file.string() + ": cannot open");
    std::string out;
    char buffer[1 << 16];
    int n = 0;
    while ((n = gzread(in, buffer, sizeof buffer)) > 0) out.append(buffer, std::size_t(n));
    const bool failed = n < 0;
    gzclose(in);
    if (failed) throw SceneError(file.string() + ": not a valid gzip file");
    return out;
}

// VTK readers report errors through its output window, not the return value:
// a reader that produced nothing failed.
void run_reader(vtkAlgorithm* reader, const std::filesystem::path& file) {
    reader->Update();
    if (reader->GetErrorCode() != 0) {
        throw SceneError(file.string() + ": the VTK reader failed (error code " +
                         std::to_string(reader->GetErrorCode()) + ")");
    }
}

// OFF (Object File Format, as CGAL's meshes): VTK 9.1 has no reader for it.
vtkSmartPointer<vtkPolyData> read_off(const std::filesystem::path& file) {
    std::ifstream in(file);
    if (!in) throw SceneError(file.string() + ": cannot open");
    auto next_line = [&](std::string& line) {
        while (std::getline(in, line)) {
            const auto hash = line.find('#');
            if (hash != std::string::npos) line.resize(hash);
            if (line.find_first_not_of(" \t\r") != std::string::npos) return true;
        }
        return false;
    };
    std::string line;
    if (!next_line(line) || line.rfind("OFF", 0) != 0) {
        throw SceneError(file.string() + ": expected the OFF header line");
    }
    std::istringstream counts(line.substr(3));
    long long vertices = -1, faces = -1;
    if (!(counts >> vertices >> faces)) {
        if (!next_line(line)) throw SceneError(file.string() + ": expected vertex and face counts");
        std::istringstream again(line);
        again >> vertices >> faces;
    }
    if (vertices < 0 || faces < 0) {
        throw SceneError(file.string() + ": expected vertex and face counts after OFF");
    }
    auto points = vtkSmartPointer<vtkPoints>::New();
    points->SetDataTypeToFloat();
    points->SetNumberOfPoints(vertices);
    for (long long i = 0; i < vertices; ++i) {
        double p[3];
        if (!next_line(line) || !(std::istringstream(line) >> p[0] >> p[1] >> p[2])) {
            throw SceneError(file.string() + ": vertex " + std::to_string(i) + ": expected x y z");
        }
        points->SetPoint(i, p);
    }
    auto polys = vtkSmartPointer<vtkCellArray>::New();
    for (long long i = 0; i < faces; ++i) {
        std::istringstream face(next_line(line) ? line : std::string());
        long long n = 0;
        if (!(face >> n) || n < 3 || n > 1000000) {
            throw SceneError(file.string() + ": face " + std::to_string(i) +
                             ": expected a vertex count of at least 3");
        }
        polys->InsertNextCell(static_cast<int>(n));
        for (long long k = 0; k < n; ++k) {
            long long id = -1;
            if (!(face >> id) || id < 0 || id >= vertices) {
                throw SceneError(file.string() + ": face " + std::to_string(i) +
                                 ": vertex index out of range");
            }
            polys->InsertCellPoint(vtkIdType(id));
        }
    }
    auto mesh = vtkSmartPointer<vtkPolyData>::New();
    mesh->SetPoints(points);
    mesh->SetPolys(polys);
    return mesh;
}

vtkSmartPointer<vtkPolyData> read_mesh(const std::filesystem::path& file) {
    const std::string name = lower(file.filename().string());
    auto output = [&](vtkAlgorithm* reader) {
        run_reader(reader, file);
        auto mesh = vtkSmartPointer<vtkPolyData>::New();
        mesh->ShallowCopy(vtkPolyData::SafeDownCast(reader->GetOutputDataObject(0)));
        return mesh;
    };
    if (ends_with(name, ".ply.gz")) {
        // vtkPLYReader cannot read gzip; the dragon ships gzipped ASCII PLY.
        vtkNew<vtkPLYReader> reader;
        reader->SetInputString(gunzip(file));
        reader->ReadFromInputStringOn();
        return output(reader);
    }
    if (ends_with(name, ".ply")) {
        vtkNew<vtkPLYReader> reader;
        reader->SetFileName(file.c_str());
        return output(reader);
    }
    if (ends_with(name, ".obj")) {
        vtkNew<vtkOBJReader> reader;
        reader->SetFileName(file.c_str());
        return output(reader);
    }
    if (ends_with(name, ".stl")) {
        vtkNew<vtkSTLReader> reader;
        reader->SetFileName(file.c_str());
        return output(reader);
    }
    if (ends_with(name, ".vtp")) {
        vtkNew<vtkXMLPolyDataReader> reader;
        reader->SetFileName(file.c_str());
        return output(reader);
    }
    if (ends_with(name, ".off")) return read_off(file);
    throw SceneError(file.string() +
                     ": unknown mesh format; expected .ply, .ply.gz, .obj, .stl, "
                     ".vtp or .off");
}

vtkSmartPointer<vtkPolyData> procedural_mesh(const Mesh& mesh) {
    if (mesh.shape == Mesh::Shape::sphere) {
        // A UV sphere of resolution r has about 2·r·(r - 1) triangles.
        const int r = std::max(3, int(std::lround(std::sqrt(double(mesh.triangles) / 2))) + 1);
        vtkNew<vtkSphereSource> sphere;
        sphere->SetThetaResolution(r);
        sphere->SetPhiResolution(r);
        sphere->SetRadius(0.5);
        sphere->Update();
        return sphere->GetOutput();
    }
    // A height field z = 0.1·sin(6x)·cos(6y): r² quads, 2·r² triangles.
    const int r = std::max(1, int(std::lround(std::sqrt(double(mesh.triangles) / 2))));
    vtkNew<vtkPlaneSource> plane;
    plane->SetResolution(r, r);
    plane->Update();
    vtkSmartPointer<vtkPolyData> out = plane->GetOutput();
    vtkPoints* points = out->GetPoints();
    for (vtkIdType i = 0; i < points->GetNumberOfPoints(); ++i) {
        double p[3];
        points->GetPoint(i, p);
        p[2] = 0.1 * std::sin(6 * p[0]) * std::cos(6 * p[1]);
        points->SetPoint(i, p);
    }
    return out;
}

vtkSmartPointer<vtkImageData> read_volume(const Volume& volume) {
    const std::filesystem::path& file = volume.file;
    const std::string name = lower(file.filename().string());
    auto output = [&](vtkAlgorithm* reader) {
        run_reader(reader, file);
        auto image = vtkSmartPointer<vtkImageData>::New();
        image->ShallowCopy(vtkImageData::SafeDownCast(reader->GetOutputDataObject(0)));
        if (image->GetNumberOfPoints() == 0 || !image->GetPointData()->GetScalars()) {
            throw SceneError(file.string() + ": the volume has no voxels");
        }
        return image;
    };
    if (volume.raw) {
        const RawHeader& raw = *volume.raw;
        vtkNew<vtkImageReader2> reader;
        reader->SetFileName(file.c_str());
        reader->SetFileDimensionality(3);
        reader->SetDataExtent(0, raw.dimensions[0] - 1, 0, raw.dimensions[1] - 1, 0,
                              raw.dimensions[2] - 1);
        reader->SetDataSpacing(raw.spacing.data());
        switch (raw.type) {
            case RawHeader::Type::uint8:
                reader->SetDataScalarTypeToUnsignedChar();
                break;
            case RawHeader::Type::uint16:
                reader->SetDataScalarTypeToUnsignedShort();
                break;
            case RawHeader::Type::float32:
                reader->SetDataScalarTypeToFloat();
                break;
        }
        if (raw.little_endian) {
            reader->SetDataByteOrderToLittleEndian();
        } else {
            reader->SetDataByteOrderToBigEndian();
        }
        const auto expected = std::uintmax_t(raw.dimensions[0]) * raw.dimensions[1] *
                              raw.dimensions[2] *
                              (raw.type == RawHeader::Type::uint8    ? 1
                               : raw.type == RawHeader::Type::uint16 ? 2
                                                                     : 4);
        std::error_code ec;
        const auto size = std::filesystem::file_size(file, ec);
        if (ec || size < expected) {
            throw SceneError(file.string() + ": raw volume too small, got " +
                             std::to_string(ec ? 0 : size) + " bytes but the header needs " +
                             std::to_string(expected));
        }
        return output(reader);
    }
    if (ends_with(name, ".vti")) {
        vtkNew<vtkXMLImageDataReader> reader;
        reader->SetFileName(file.c_str());
        return output(reader);
    }
    if (ends_with(name, ".mha") || ends_with(name, ".mhd")) {
        vtkNew<vtkMetaImageReader> reader;
        reader->SetFileName(file.c_str());
        return output(reader);
    }
    if (ends_with(name, ".nii") || ends_with(name, ".nii.gz")) {
        vtkNew<vtkNIFTIImageReader> reader;
        reader->SetFileName(file.c_str());
        return output(reader);
    }
    throw SceneError(file.string() +
                     ": unknown volume format; expected .vti, .mha, .mhd, .nii, "
                     ".nii.gz, or a raw file with a \"raw\" header");
}

// Three soft blobs of different density: smooth gradients for shading and
// features along every axis for slab compositing.
vtkSmartPointer<vtkImageData> procedural_volume(const Volume& volume) {
    const auto& d = volume.dimensions;
    auto image = vtkSmartPointer<vtkImageData>::New();
    image->SetDimensions(d[0], d[1], d[2]);
    image->AllocateScalars(VTK_UNSIGNED_CHAR, 1);
    auto* voxels = static_cast<unsigned char*>(image->GetScalarPointer());
    const double blobs[3][5] = {// centre x y z, radius, density
                                {0.35, 0.4, 0.4, 0.25, 255},
                                {0.65, 0.6, 0.55, 0.2, 170},
                                {0.5, 0.5, 0.75, 0.15, 110}};
    std::size_t i = 0;
    for (int z = 0; z < d[2]; ++z) {
        for (int y = 0; y < d[1]; ++y) {
            for (int x = 0; x < d[0]; ++x, ++i) {
                const double p[3] = {(x + .5) / d[0], (y + .5) / d[1], (z + .5) / d[2]};
                double v = 0;
                for (const auto& b : blobs) {
                    const double r2 = (p[0] - b[0]) * (p[0] - b[0]) +
                                      (p[1] - b[1]) * (p[1] - b[1]) + (p[2] - b[2]) * (p[2] - b[2]);
                    v = std::max(v, b[4] * std::exp(-r2 / (b[3] * b[3])));
                }
                voxels[i] = static_cast<unsigned char>(std::clamp(v, 0.0, 255.0));
            }
        }
    }
    return image;
}

// Triangles as one connectivity list in Morton order.
std::vector<vtkIdType> sorted_triangles(vtkPolyData* mesh) {
    vtkCellArray* polys = mesh->GetPolys();
    std::vector<vtkIdType> triangles;
    triangles.reserve(std::size_t(polys->GetNumberOfCells()) * 3);
    auto it = vtk::TakeSmartPointer(polys->NewIterator());
    for (it->GoToFirstCell(); !it->IsDoneWithTraversal(); it->GoToNextCell()) {
        const vtkIdType* ids = nullptr;
        vtkIdType n = 0;
        it->GetCurrentCell(n, ids);
        if (n == 3) triangles.insert(triangles.end(), ids, ids + 3);
    }
    const std::size_t count = triangles.size() / 3;
    std::vector<std::array<float, 3>> centroids(count);
    vtkPoints* points = mesh->GetPoints();
    for (std::size_t t = 0; t < count; ++t) {
        double c[3] = {0, 0, 0};
        for (int k = 0; k < 3; ++k) {
            double p[3];
            points->GetPoint(triangles[t * 3 + k], p);
            for (int a = 0; a < 3; ++a) c[a] += p[a] / 3;
        }
        centroids[t] = {float(c[0]), float(c[1]), float(c[2])};
    }
    std::vector<vtkIdType> sorted(triangles.size());
    const auto order = morton_order(centroids);
    for (std::size_t t = 0; t < count; ++t) {
        std::copy_n(&triangles[std::size_t(order[t]) * 3], 3, &sorted[t * 3]);
    }
    return sorted;
}

// A mesh ready for drawing: normals, triangles in Morton order, culling
// pieces of at least `min_piece` triangles, and every range the upload
// asks for cached.
LoadedMesh loaded_mesh(const Mesh& description, vtkPolyData* normalized,
                       std::size_t min_piece = 1) {
    vtkNew<vtkPolyDataNormals> normals;
    normals->SetInputData(normalized);
    normals->SplittingOff();
    normals->ConsistencyOff();
    normals->ComputePointNormalsOn();
    normals->ComputeCellNormalsOff();
    normals->Update();

    LoadedMesh loaded;
    loaded.description = &description;
    loaded.triangles = sorted_triangles(normals->GetOutput());
    loaded.points = vtkSmartPointer<vtkPolyData>::New();
    loaded.points->SetPoints(normals->GetOutput()->GetPoints());
    loaded.points->GetPointData()->SetNormals(normals->GetOutput()->GetPointData()->GetNormals());
    // Filled now, on this thread: bounds and ranges are cached on first
    // use, and pipes must only ever read them.
    // Uploading vertex buffers asks for every component's range (VTK's
    // shift and scale); a range not cached yet would be written into
    // the array's information by two pipes at once.
    loaded.points->GetPoints()->GetBounds();
    for (vtkDataArray* array :
         {loaded.points->GetPoints()->GetData(), loaded.points->GetPointData()->GetNormals()}) {
        for (int c = -1; c < array->GetNumberOfComponents(); ++c) {
            array->GetRange(c);
            double range[2];
            array->GetFiniteRange(range, c);
        }
    }
    const std::size_t count = loaded.triangles.size() / 3;
    loaded.chunk = std::max(min_piece, (count + pieces_per_mesh - 1) / pieces_per_mesh);
    return loaded;
}

// `mesh` with about `lod` of its triangles, for frames drawn while the
// camera moves. Quadric clustering: one pass over the triangles into a
// grid of cells, the vertices of each cell merged at the point that keeps
// their faces' planes best, in time linear in the triangles.
vtkSmartPointer<vtkPolyData> decimated(vtkPolyData* mesh, double lod) {
    const double wanted = double(mesh->GetNumberOfPolys()) * lod;
    auto cluster = [&](int cells) {
        vtkNew<vtkQuadricClustering> c;
        c->SetInputData(mesh);
        c->SetNumberOfDivisions(cells, cells, cells);
        c->AutoAdjustNumberOfDivisionsOff();
        c->UseInputPointsOff();
        c->CopyCellDataOff();
        c->Update();
        return vtkSmartPointer<vtkPolyData>(c->GetOutput());
    };
    // A surface crosses some k^2 cells of a k^3 grid, each left with about
    // two triangles; how many depends on the surface's area against its
    // box, so k is corrected from what the first grid gave.
    int cells = std::clamp(int(std::lround(std::sqrt(wanted / 2))), 2, 4096);
    vtkSmartPointer<vtkPolyData> out = cluster(cells);
    for (int pass = 0; pass < 2; ++pass) {
        const double got = double(out->GetNumberOfPolys());
        if (got > 0 && std::abs(got / wanted - 1) < 0.25) break;
        const double correction = got > 0 ? std::sqrt(wanted / got) : 2;
        const int next = std::clamp(int(std::lround(cells * correction)), 2, 4096);
        if (next == cells) break;
        cells = next;
        out = cluster(cells);
    }
    if (out->GetNumberOfPolys() == 0) return mesh;
    return out;
}

void extend(std::array<double, 6>& box, const double* b) {
    for (int a = 0; a < 3; ++a) {
        box[2 * a] = std::min(box[2 * a], b[2 * a]);
        box[2 * a + 1] = std::max(box[2 * a + 1], b[2 * a + 1]);
    }
}

}  // namespace

SceneData::SceneData(Scene scene, double lod) : impl_(std::make_unique<Impl>()) {
    if (!(lod > 0 && lod <= 1)) {
        throw std::invalid_argument("scene: expected 0 < lod <= 1, got " + std::to_string(lod));
    }
    impl_->scene = std::move(scene);
    const Scene& s = impl_->scene;
    constexpr double inf = std::numeric_limits<double>::infinity();
    std::array<double, 6> box{inf, -inf, inf, -inf, inf, -inf};

    std::vector<vtkSmartPointer<vtkPolyData>> raw_meshes;
    for (const Mesh& mesh : s.meshes) {
        auto data = mesh.file.empty() ? procedural_mesh(mesh) : read_mesh(mesh.file);
        vtkNew<vtkTriangleFilter> triangulate;
        triangulate->SetInputData(data);
        triangulate->PassVertsOff();
        triangulate->PassLinesOff();
        triangulate->Update();
        vtkSmartPointer<vtkPolyData> triangles = triangulate->GetOutput();
        if (triangles->GetNumberOfPolys() == 0) {
            throw SceneError(
                (mesh.file.empty() ? std::string("procedural mesh") : mesh.file.string()) +
                ": the mesh has no triangles");
        }
        extend(box, triangles->GetBounds());
        raw_meshes.push_back(triangles);
    }
    std::vector<vtkSmartPointer<vtkImageData>> raw_volumes;
    for (const Volume& volume : s.volumes) {
        auto image = volume.file.empty() ? procedural_volume(volume) : read_volume(volume);
        extend(box, image->GetBounds());
        raw_volumes.push_back(image);
    }

    // Fit the union of all bounds into [-0.5, 0.5]^3, keeping proportions.
    const double extent = std::max({box[1] - box[0], box[3] - box[2], box[5] - box[4], 1e-30});
    const double scale = 1 / extent;
    const double centre[3] = {(box[0] + box[1]) / 2, (box[2] + box[3]) / 2, (box[4] + box[5]) / 2};

    for (std::size_t m = 0; m < raw_meshes.size(); ++m) {
        vtkPolyData* in = raw_meshes[m];
        auto points = vtkSmartPointer<vtkPoints>::New();
        points->SetDataTypeToFloat();
        points->SetNumberOfPoints(in->GetNumberOfPoints());
        for (vtkIdType i = 0; i < in->GetNumberOfPoints(); ++i) {
            double p[3];
            in->GetPoint(i, p);
            for (int a = 0; a < 3; ++a) p[a] = (p[a] - centre[a]) * scale;
            points->SetPoint(i, p);
        }
        auto normalized = vtkSmartPointer<vtkPolyData>::New();
        normalized->SetPoints(points);
        normalized->SetPolys(in->GetPolys());
        impl_->meshes.push_back(loaded_mesh(s.meshes[m], normalized));
        if (lod < 1)
            impl_->coarse.push_back(
                loaded_mesh(s.meshes[m], decimated(normalized, lod), min_coarse_piece));
    }
    for (std::size_t v = 0; v < raw_volumes.size(); ++v) {
        vtkImageData* image = raw_volumes[v];
        double origin[3], spacing[3];
        image->GetOrigin(origin);
        image->GetSpacing(spacing);
        for (int a = 0; a < 3; ++a) {
            origin[a] = (origin[a] - centre[a]) * scale;
            spacing[a] *= scale;
        }
        LoadedVolume loaded;
        loaded.description = &s.volumes[v];
        loaded.image = vtkSmartPointer<vtkImageData>::New();
        loaded.image->ShallowCopy(image);
        loaded.image->SetOrigin(origin);
        loaded.image->SetSpacing(spacing);
        loaded.image->GetBounds();
        double range[2];
        loaded.image->GetPointData()->GetScalars()->GetRange(range);
        loaded.scalar_range = {range[0], range[1]};
        impl_->volumes.push_back(std::move(loaded));
    }
}

SceneData::~SceneData() = default;

const Scene& SceneData::scene() const { return impl_->scene; }

std::size_t SceneData::triangles() const {
    std::size_t n = 0;
    for (const auto& m : impl_->meshes) n += m.triangles.size() / 3;
    return n;
}

std::size_t SceneData::coarse_triangles() const {
    if (impl_->coarse.empty()) return triangles();
    std::size_t n = 0;
    for (const auto& m : impl_->coarse) n += m.triangles.size() / 3;
    return n;
}

std::size_t SceneData::voxels() const {
    std::size_t n = 0;
    for (const auto& v : impl_->volumes) n += std::size_t(v.image->GetNumberOfPoints());
    return n;
}

}  // namespace tessera::render
