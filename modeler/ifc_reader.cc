#include "modeler/ifc_reader.h"

#include <ifcpp/IFC4/include/IfcBuildingStorey.h>
#include <ifcpp/IFC4/include/IfcLabel.h>
#include <ifcpp/IFC4/include/IfcOpeningElement.h>
#include <ifcpp/IFC4/include/IfcPresentationStyle.h>
#include <ifcpp/IFC4/include/IfcProject.h>
#include <ifcpp/geometry/Carve/GeometryConverter.h>
#include <ifcpp/model/BuildingModel.h>
#include <ifcpp/reader/ReaderSTEP.h>

#include <algorithm>
#include <carve/triangulator.hpp>
#include <cctype>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <iterator>
#include <map>
#include <set>

#include "engine/mutex.h"

namespace cellar {
namespace {

// IFC++ keeps text as wide strings of code points: back to UTF-8.
std::string Utf8(const std::wstring& w) {
  std::string s;
  for (wchar_t wc : w) {
    const uint32_t c = uint32_t(wc);
    if (c < 0x80) {
      s += char(c);
    } else if (c < 0x800) {
      s += char(0xC0 | (c >> 6)), s += char(0x80 | (c & 0x3F));
    } else if (c < 0x10000) {
      s += char(0xE0 | (c >> 12)), s += char(0x80 | ((c >> 6) & 0x3F)),
          s += char(0x80 | (c & 0x3F));
    } else {
      s += char(0xF0 | (c >> 18)), s += char(0x80 | ((c >> 12) & 0x3F));
      s += char(0x80 | ((c >> 6) & 0x3F)), s += char(0x80 | (c & 0x3F));
    }
  }
  return s;
}

std::string OneLine(std::string s) {
  std::replace(s.begin(), s.end(), '\n', ' ');
  while (!s.empty() && (s.back() == ' ' || s.back() == '\r')) s.pop_back();
  return s;
}

// The errors IFC++ reports, each on one line, with the entity it names when it names one.
struct Messages {
  std::vector<std::string> errors;
  static void Receive(void* self, shared_ptr<StatusCallback::Message> m) {
    if (m->m_message_type != StatusCallback::MESSAGE_TYPE_ERROR) return;
    std::string text = OneLine(Utf8(m->m_message_text));
    if (m->m_entity != nullptr) {
      text = std::string(m->m_entity->className()) + " #" +
             std::to_string(m->m_entity->m_entity_id) + ": " + text;
    }
    static_cast<Messages*>(self)->errors.push_back(text);
  }
};

// Representations that are no body (a wall's axis, a slab's footprint, a bounding box).
bool IsBody(const RepresentationData& r) {
  const std::string id = Utf8(r.m_representation_identifier);
  for (const char* not_body : {"Axis", "FootPrint", "Box", "BoundingBox", "Annotation", "Profile",
                               "Clearance", "Reference"}) {
    if (id == not_body) return false;
  }
  return true;
}

struct Collector {
  shared_ptr<BuildingModel> ifc;
  IfcModelTriangles* out;
  std::map<int, uint32_t> colour_of_style;  // IFC++'s style id -> index into out->colours
  std::set<int> added;  // entity ids: a product both aggregated and contained is added once

  uint32_t Colour(const std::vector<shared_ptr<AppearanceData>>& appearances) {
    for (const shared_ptr<AppearanceData>& a : appearances) {
      if (!a || (a->m_apply_to_geometry_type != AppearanceData::GEOM_TYPE_SURFACE &&
                 a->m_apply_to_geometry_type != AppearanceData::GEOM_TYPE_ANY)) {
        continue;
      }
      auto it = colour_of_style.find(a->m_step_style_id);
      if (it != colour_of_style.end()) return it->second;
      IfcSurfaceColour c;
      c.name = "IfcSurfaceStyle #" + std::to_string(a->m_step_style_id);
      auto e = ifc->getMapIfcEntities().find(a->m_step_style_id);
      if (e != ifc->getMapIfcEntities().end()) {
        auto style = dynamic_pointer_cast<IfcPresentationStyle>(e->second);
        if (style && style->m_Name && !style->m_Name->m_value.empty()) {
          c.name = Utf8(style->m_Name->m_value);
        }
      }
      c.diffuse = Vec3f(float(a->m_color_diffuse.r()), float(a->m_color_diffuse.g()),
                        float(a->m_color_diffuse.b()));
      const uint32_t index = uint32_t(out->colours.size());
      out->colours.push_back(c);
      colour_of_style.emplace(a->m_step_style_id, index);
      return index;
    }
    return 0;
  }

  void AddMeshSet(shared_ptr<carve::mesh::MeshSet<3>> meshset, const carve::math::Matrix& to_world,
                  uint32_t colour, IfcProductTriangles* p) {
    CSG_Adapter::retriangulateMeshSet(meshset);
    std::vector<carve::geom::vector<3>> corners;
    std::vector<carve::geom::vector<2>> projected;
    std::vector<carve::triangulate::tri_idx> tris;
    for (const carve::mesh::Mesh<3>* mesh : meshset->meshes) {
      for (carve::mesh::Face<3>* face : mesh->faces) {
        corners.clear();
        carve::mesh::Edge<3>* e = face->edge;
        for (size_t i = 0; i < face->nVertices(); ++i, e = e->next) {
          corners.push_back(to_world * e->vert->v);
        }
        auto emit = [&](size_t a, size_t b, size_t c) {
          std::array<Vec3d, 3> t;
          for (int k = 0; k < 3; ++k) {
            const carve::geom::vector<3>& v = corners[k == 0 ? a : (k == 1 ? b : c)];
            t[size_t(k)] = Vec3d(v.x, v.y, v.z);
          }
          p->triangles.push_back(t);
          p->colour.push_back(colour);
        };
        if (corners.size() == 3) {
          emit(0, 1, 2);
        } else if (corners.size() > 3) {
          // A face retriangulateMeshSet left whole (it keeps the faces when its result fails
          // Carve's closure check): triangulated in its plane.
          face->getProjectedVertices(projected);
          tris.clear();
          carve::triangulate::triangulate(projected, tris);
          for (const auto& t : tris) emit(t.a, t.b, t.c);
        }
      }
    }
  }

  void AddProduct(ProductShapeData& shape, int storey) {
    if (shape.m_ifc_object_definition.expired() || !added.insert(shape.m_entity_id).second) return;
    shared_ptr<IfcObjectDefinition> def(shape.m_ifc_object_definition);
    if (dynamic_pointer_cast<IfcBuildingStorey>(def)) {
      storey = int(out->storeys.size());
      out->storeys.push_back(def->m_Name ? Utf8(def->m_Name->m_value) : "");
    }
    IfcProductTriangles p;
    p.ifc_class = def->className();
    p.name = def->m_Name ? Utf8(def->m_Name->m_value) : "";
    p.storey = storey;
    const carve::math::Matrix to_world = shape.getTransform();
    for (const shared_ptr<RepresentationData>& r : shape.m_vec_representations) {
      if (!r || !IsBody(*r)) continue;
      for (const shared_ptr<ItemShapeData>& item : r->m_vec_item_data) {
        if (!item) continue;
        uint32_t colour = Colour(item->m_vec_item_appearances);
        if (colour == 0) colour = Colour(r->m_vec_representation_appearances);
        for (auto& m : item->m_meshsets) AddMeshSet(m, to_world, colour, &p);
        for (auto& m : item->m_meshsets_open) AddMeshSet(m, to_world, colour, &p);
      }
    }
    if (!p.triangles.empty()) out->products.push_back(std::move(p));
    for (const shared_ptr<ProductShapeData>& child : shape.getChildren()) {
      if (child) AddProduct(*child, storey);
    }
  }
};

// Held while IFC++ converts a model: Carve's epsilon, which the conversion sets from the model's
// units, is one per process (state outside Cellar, so nothing here is CELLAR_GUARDED_BY it).
Mutex carve_settings;

}  // namespace

std::string StepFileSchema(const std::string& file) {
  std::ifstream in(file, std::ios::binary);
  std::string head(4096, '\0');
  in.read(&head[0], std::streamsize(head.size()));
  head.resize(size_t(in.gcount()));
  for (char& c : head) c = char(std::toupper(static_cast<unsigned char>(c)));
  if (head.find("ISO-10303-21") == std::string::npos) return "";
  const size_t at = head.find("FILE_SCHEMA");
  if (at == std::string::npos) return "";
  const size_t open = head.find('\'', at);
  const size_t close = open == std::string::npos ? open : head.find('\'', open + 1);
  if (close == std::string::npos) return "";
  return head.substr(open + 1, close - open - 1);
}

Status ReadIfcProducts(const std::string& file, IfcModelTriangles* model) {
  *model = IfcModelTriangles();
  model->colours.push_back({"default", Vec3f(0.6f, 0.6f, 0.6f)});
  std::ifstream in(file, std::ios::binary);
  if (!in) return Status::InvalidArgument(file + ": cannot read: " + std::strerror(errno));
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) return Status::InvalidArgument(file + ": cannot read: " + std::strerror(errno));
  auto refuse = [&](const std::string& why) {
    return Status::InvalidArgument(file + ": not a model Cellar can read (" + why + ")");
  };
  model->schema = StepFileSchema(file);
  if (model->schema.empty()) return refuse("no ISO-10303-21 header naming a FILE_SCHEMA");
  // IFC++ reads what a cut file holds without a word: its end is checked here.
  size_t end = text.find_last_not_of(" \t\r\n");
  const std::string kEnd = "END-ISO-10303-21;";
  if (end == std::string::npos || end + 1 < kEnd.size() ||
      text.compare(end + 1 - kEnd.size(), kEnd.size(), kEnd) != 0) {
    return refuse("cut short: it does not end with " + kEnd);
  }
  MutexLock lock(&carve_settings);
  Messages messages;
  try {
    shared_ptr<BuildingModel> ifc(new BuildingModel());
    ifc->setMessageCallBack(&messages, &Messages::Receive);
    ReaderSTEP reader;
    reader.setMessageCallBack(&messages, &Messages::Receive);
    // loadModelFromFile needs the en_US.UTF-8 locale installed (it refuses to read without);
    // from memory the reader only switches LC_NUMERIC to "C" while it parses.
    reader.loadModelFromString(text, ifc);
    std::string().swap(text);
    if (ifc->getMapIfcEntities().empty()) {
      return refuse("IFC++: " + (messages.errors.empty() ? std::string("no entity in it")
                                                         : messages.errors.front()));
    }
    for (const auto& [id, e] : ifc->getMapIfcEntities()) {
      model->opening_elements += dynamic_pointer_cast<IfcOpeningElement>(e) != nullptr;
    }
    GeometryConverter geometry(ifc);
    geometry.setMessageCallBack(&messages, &Messages::Receive);
    geometry.convertGeometry();
    Collector collect{ifc, model, {}};
    // The spatial structure from the project down (storeys, spaces, the elements they hold),
    // then whatever lies outside it.
    std::map<int, shared_ptr<ProductShapeData>>& shapes = geometry.getShapeInputData();
    for (auto& [id, shape] : shapes) {
      if (shape && !shape->m_ifc_object_definition.expired() &&
          dynamic_pointer_cast<IfcProject>(
              shared_ptr<IfcObjectDefinition>(shape->m_ifc_object_definition))) {
        collect.AddProduct(*shape, -1);
      }
    }
    for (auto& [id, object] : geometry.getObjectsOutsideSpatialStructure()) {
      auto it = shapes.find(id);
      if (it != shapes.end() && it->second) collect.AddProduct(*it->second, -1);
    }
    // What IFC++ could not read or build (an entity of a variant it does not know, a solid whose
    // boolean failed): reported, the rest imported.
    std::sort(messages.errors.begin(), messages.errors.end());
    messages.errors.erase(std::unique(messages.errors.begin(), messages.errors.end()),
                          messages.errors.end());
    constexpr size_t kMaxLines = 20;
    for (size_t i = 0; i < messages.errors.size() && i < kMaxLines; ++i) {
      model->problems.push_back("IFC++: " + messages.errors[i]);
    }
    if (messages.errors.size() > kMaxLines) {
      model->problems.push_back("IFC++: " + std::to_string(messages.errors.size() - kMaxLines) +
                                " more errors");
    }
    geometry.clearInputCache();
  } catch (const std::exception& e) {
    return refuse(std::string("IFC++: ") + OneLine(e.what()));
  } catch (const carve::exception& e) {
    return refuse("Carve: " + OneLine(e.str()));
  } catch (...) {
    return refuse("IFC++ failed");
  }
  if (model->products.empty()) return refuse(model->schema + ", no product with geometry");
  return Status::OK();
}

}  // namespace cellar
