"""Decodes DIR/<type>.bin with the generated Python module rigrecon.<type> and prints every field in the
canonical form of bus::DumpWire (sorted "path=value", integers decimal, float/double as IEEE bit hex)."""
import importlib
import struct
import sys

PRIMS = {"int8_t", "int16_t", "int32_t", "int64_t", "byte", "boolean", "float", "double", "string"}


def dump(path, value, typename, out):
    if isinstance(value, (list, tuple)) and typename != "byte":
        for i, v in enumerate(value):
            dump(f"{path}[{i}]", v, typename, out)
        return
    if typename == "double":
        out.append(f"{path}=d{struct.unpack('>Q', struct.pack('>d', value))[0]:016x}")
    elif typename == "float":
        out.append(f"{path}=f{struct.unpack('>I', struct.pack('>f', value))[0]:08x}")
    elif typename == "boolean":
        out.append(f"{path}={1 if value else 0}")
    elif typename == "string":
        out.append(f"{path}={value}")
    elif typename in PRIMS:
        out.append(f"{path}={int(value)}")
    else:
        for name, tn in zip(value.__slots__, value.__typenames__):
            dump(f"{path}.{name}" if path else name, getattr(value, name), tn.split(".")[-1], out)


def main():
    directory, typename = sys.argv[1], sys.argv[2]
    module = importlib.import_module(f"rigrecon.{typename}")
    cls = getattr(module, typename)
    with open(f"{directory}/{typename}.bin", "rb") as fh:
        msg = cls.decode(fh.read())
    out = []
    dump("", msg, typename, out)
    sys.stdout.write("".join(line + "\n" for line in sorted(out)))


if __name__ == "__main__":
    main()
