// Writes an IFC file again in IFC4's entity layout, through IFC++ (which reads IFC 2x3 into its
// IFC4 classes): `rewrite_ifc4 IN OUT`. It turns the Duplex (IFC 2x3) into an IFC4 file of real
// size for bench/ifc/run, the machine holding no IFC4 model of a building. The result is IFC++'s
// writing, not an IFC4 exporter's: the same entities as the 2x3 file (IfcDoor with IFC4's
// PredefinedType and OperationType, left unset), none of IFC4's own geometry.
#include <ifcpp/model/BuildingModel.h>
#include <ifcpp/reader/ReaderSTEP.h>
#include <ifcpp/writer/WriterSTEP.h>

#include <cstdio>
#include <fstream>
#include <iterator>
#include <sstream>
#include <string>

namespace {

int errors = 0;

void CountError(void*, shared_ptr<StatusCallback::Message> m) {
  if (m->m_message_type != StatusCallback::MESSAGE_TYPE_ERROR) return;
  ++errors;
  const std::wstring& w = m->m_message_text;
  std::fprintf(stderr, "rewrite_ifc4: IFC++: %s\n", std::string(w.begin(), w.end()).c_str());
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: rewrite_ifc4 IN.ifc OUT.ifc\n");
    return 2;
  }
  std::ifstream in(argv[1], std::ios::binary);
  if (!in) {
    std::fprintf(stderr, "rewrite_ifc4: %s: cannot read\n", argv[1]);
    return 1;
  }
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  int self = 0;
  try {
    shared_ptr<BuildingModel> model(new BuildingModel());
    model->setMessageCallBack(&self, &CountError);
    ReaderSTEP reader;
    reader.setMessageCallBack(&self, &CountError);
    reader.loadModelFromString(text, model);
    if (errors > 0 || model->getMapIfcEntities().empty()) return 1;
    WriterSTEP writer;
    std::stringstream written;
    writer.writeModelToStream(written, model);
    // IFC++ keeps the header it read (FILE_SCHEMA included) and drops HEADER; and its ENDSEC;
    // the header is written anew around its FILE_DESCRIPTION and FILE_NAME lines.
    const std::string body = written.str();
    const size_t data = body.find("DATA;");
    const size_t description = body.find("FILE_DESCRIPTION");
    const size_t name = body.find("FILE_NAME");
    if (data == std::string::npos || description == std::string::npos ||
        name == std::string::npos) {
      std::fprintf(stderr, "rewrite_ifc4: IFC++ wrote no header and DATA section\n");
      return 1;
    }
    auto line = [&](size_t at) { return body.substr(at, body.find(";\n", at) + 2 - at); };
    std::ofstream out(argv[2], std::ios::binary);
    out << "ISO-10303-21;\nHEADER;\n"
        << line(description) << line(name) << "FILE_SCHEMA(('IFC4'));\nENDSEC;\n"
        << body.substr(data);
    if (!out.flush()) {
      std::fprintf(stderr, "rewrite_ifc4: %s: cannot write\n", argv[2]);
      return 1;
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "rewrite_ifc4: IFC++: %s\n", e.what());
    return 1;
  }
  return 0;
}
