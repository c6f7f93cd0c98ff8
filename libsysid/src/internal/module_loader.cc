#include "internal/module_loader.h"

#include <dlfcn.h>
#include <unistd.h>

#include <algorithm>
#include <map>
#include <mutex>
#include <string>
#include <vector>

// The install layout's folder of the modules relative to the program's folder, from
// CMAKE_INSTALL_BINDIR and CMAKE_INSTALL_LIBDIR (libsysid/CMakeLists.txt).
#ifndef FLAPKIT_MODULES_FROM_BINDIR
#define FLAPKIT_MODULES_FROM_BINDIR "../lib/flapkit"
#endif

namespace sysid::internal {
namespace {

std::string Folder(const std::string& file) {
  const size_t slash = file.rfind('/');
  return slash == std::string::npos ? std::string(".") : file.substr(0, slash);
}

std::vector<std::string> Folders() {
  std::vector<std::string> bases;
  std::vector<char> buf(4096);
  const ssize_t n = ::readlink("/proc/self/exe", buf.data(), buf.size() - 1);
  if (n > 0) bases.push_back(Folder(std::string(buf.data(), static_cast<size_t>(n))));
  Dl_info info{};
  // This code's own object: the program itself (static libsysid) or libflapkit_sysid.so.
  if (::dladdr(reinterpret_cast<void*>(&ModuleSearchPath), &info) != 0 && info.dli_fname &&
      info.dli_fname[0] == '/') {
    bases.push_back(Folder(info.dli_fname));
  }
  std::vector<std::string> folders;
  for (const std::string& base : bases) {
    for (const std::string& sub :
         {std::string(), std::string(FLAPKIT_MODULES_FROM_BINDIR), std::string("flapkit")}) {
      const std::string f = sub.empty() ? base : base + "/" + sub;
      if (std::find(folders.begin(), folders.end(), f) == folders.end()) folders.push_back(f);
    }
  }
  return folders;
}

}  // namespace

std::string ModuleSearchPath() {
  std::string s;
  for (const std::string& f : Folders()) s += (s.empty() ? "" : ", ") + f;
  return s;
}

void* ModuleSymbol(const std::string& file, const char* symbol, std::string* error) {
  static std::mutex mutex;
  static std::map<std::string, void*> loaded;  // file -> symbol (never unloaded)
  const std::lock_guard<std::mutex> lock(mutex);
  const std::string key = file + "\n" + symbol;
  if (auto it = loaded.find(key); it != loaded.end()) return it->second;
  for (const std::string& folder : Folders()) {
    const std::string path = folder + "/" + file;
    if (::access(path.c_str(), F_OK) != 0) continue;
    void* handle = ::dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
    if (handle == nullptr) {
      const char* why = ::dlerror();
      if (error) *error = "cannot load " + path + ": " + (why ? why : "dlopen failed");
      return nullptr;
    }
    void* address = ::dlsym(handle, symbol);
    if (address == nullptr) {
      if (error) *error = path + " has no entry point " + symbol + " (a different version?)";
      return nullptr;
    }
    loaded[key] = address;
    return address;
  }
  if (error) *error = file + ", not found in " + ModuleSearchPath();
  return nullptr;
}

}  // namespace sysid::internal
