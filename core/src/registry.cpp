#include "mocart/core/registry.hpp"

#include <algorithm>
#include <iterator>
#include <stdexcept>
#include <string>

namespace mocart {

namespace {
std::list<MethodInfo>& table() {
  static std::list<MethodInfo> t(std::begin(kBuiltinMethods), std::end(kBuiltinMethods));
  return t;
}
int generation = 0;  // the registry is changed before any thread starts (registry.hpp)

template <class Pred>
const MethodInfo* findMethod(Pred p) {
  const auto& t = table();
  const auto it = std::find_if(t.begin(), t.end(), p);
  return it == t.end() ? nullptr : &*it;
}
}  // namespace

const InputInfo* inputByChannel(std::string_view channel) {
  for (const InputInfo& i : kInputs) {
    if (channel == i.channel || (i.layout_channel && channel == i.layout_channel) ||
        (i.legacy_channel && channel == i.legacy_channel))
      return &i;
  }
  return nullptr;
}

const InputInfo* inputByName(std::string_view name) {
  for (const InputInfo& i : kInputs) {
    if (name == i.name) return &i;
  }
  return nullptr;
}

const std::list<MethodInfo>& methods() { return table(); }
const MethodInfo* methodInfo(Method m) {
  return findMethod([m](const MethodInfo& i) { return i.id == m; });
}
const MethodInfo* methodByName(std::string_view name) {
  return findMethod([name](const MethodInfo& i) { return name == i.name; });
}
const MethodInfo* methodByChannel(std::string_view channel) {
  return findMethod([channel](const MethodInfo& i) { return channel == i.channel; });
}
const MethodInfo* shakeReference() {
  return findMethod([](const MethodInfo& i) { return i.shake_reference && i.make; });
}
const char* methodName(Method m) {
  const MethodInfo* i = methodInfo(m);
  return i ? i->name : "unknown";
}
int registryGeneration() { return generation; }

void addMethod(const MethodInfo& m) {
  if (methodInfo(m.id) || methodByName(m.name) || methodByChannel(m.channel)) {
    throw std::invalid_argument(std::string("method ") + m.name + ": its id, name or channel is already registered");
  }
  table().push_back(m);
  ++generation;
}

void removeMethod(Method m) {
  auto& t = table();
  const auto builtin = std::size(kBuiltinMethods);
  const auto it = std::find_if(std::next(t.begin(), static_cast<std::ptrdiff_t>(builtin)), t.end(),
                               [m](const MethodInfo& i) { return i.id == m; });
  if (it != t.end()) {
    t.erase(it);
    ++generation;
  }
}

}  // namespace mocart
