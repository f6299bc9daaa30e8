// Reading the tensors of a `torch.save` file without Python.
//
// A torch.save file (PyTorch >= 1.6) is a zip archive: `<name>/data.pkl`, a
// pickle (protocol 2) of the saved object, and one record per storage
// (`<name>/data/<key>`). libtorch's own reader (torch::pickle_load) handles
// only plain containers of tensors: it turns collections.OrderedDict (what
// state_dict() returns) into None and refuses classes it does not know (a
// PyTorch Lightning checkpoint's hyper-parameters, argparse.Namespace, ...).
// This reader unpickles any object graph: tensors
// (torch._utils._rebuild_tensor_v2 / _rebuild_parameter over their
// storages), dicts, OrderedDicts, lists, tuples, scalars and strings become
// values; every other class becomes an opaque object that is kept but never
// called. Nothing from the file is executed.
//
// Contract:
//  * ReadTorchStateDict(path) returns the state dict: the value of the
//    top-level key "state_dict" when the file holds a dict with that key
//    (Lightning and MineCLIP checkpoints), else the top-level dict itself.
//    Keys are returned as stored (no prefix stripped). Tensors are on the
//    CPU; tensors that shared a storage in the file share it here.
//  * Throws std::runtime_error naming the path on: an unreadable or non-zip
//    file (the legacy pre-1.6 format included; re-save it with a current
//    torch), a malformed pickle, an unsupported opcode, a tensor whose
//    storage record is missing or too short, no dict of tensors at the top,
//    or a state-dict entry that is not a tensor (named).
//  * Storage dtypes: float, double, half, bfloat16, int8/16/32/64, uint8,
//    bool.
#pragma once

#include <map>
#include <string>

#include <torch/torch.h>

namespace lift::reward {

std::map<std::string, torch::Tensor> ReadTorchStateDict(const std::string& path);

}  // namespace lift::reward
