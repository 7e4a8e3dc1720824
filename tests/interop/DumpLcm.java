// Decodes DIR/<type>.bin with the generated Java class rigrecon.<type> (rigrecon_lcmtypes.jar, through lcm.jar)
// and prints every field in the canonical form of bus::DumpWire: sorted "path=value" lines, integers in
// decimal, float/double as the hex of their IEEE bits.
import java.lang.reflect.Array;
import java.lang.reflect.Field;
import java.lang.reflect.Modifier;
import java.nio.file.Files;
import java.nio.file.Paths;
import java.util.ArrayList;
import java.util.Collections;
import java.util.List;

public class DumpLcm {
  static void dump(String path, Object v, List<String> out) throws Exception {
    if (v == null) return;
    Class<?> c = v.getClass();
    if (c.isArray()) {
      for (int i = 0; i < Array.getLength(v); i++) dump(path + "[" + i + "]", Array.get(v, i), out);
    } else if (v instanceof Double) {
      out.add(path + "=d" + String.format("%016x", Double.doubleToRawLongBits((Double) v)));
    } else if (v instanceof Float) {
      out.add(path + "=f" + String.format("%08x", Float.floatToRawIntBits((Float) v)));
    } else if (v instanceof Boolean) {
      out.add(path + "=" + (((Boolean) v) ? 1 : 0));
    } else if (v instanceof Number) {
      out.add(path + "=" + ((Number) v).longValue());
    } else if (v instanceof String) {
      out.add(path + "=" + v);
    } else {
      for (Field f : c.getFields()) {
        if (Modifier.isStatic(f.getModifiers())) continue;
        dump(path.isEmpty() ? f.getName() : path + "." + f.getName(), f.get(v), out);
      }
    }
  }

  public static void main(String[] args) throws Exception {
    String type = args[1];
    byte[] data = Files.readAllBytes(Paths.get(args[0], type + ".bin"));
    Object msg = Class.forName("rigrecon." + type).getConstructor(byte[].class).newInstance((Object) data);
    List<String> lines = new ArrayList<>();
    dump("", msg, lines);
    Collections.sort(lines);
    StringBuilder sb = new StringBuilder();
    for (String l : lines) sb.append(l).append('\n');
    System.out.print(sb);
  }
}
