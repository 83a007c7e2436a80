// The few UnityEngine types the binding and its sample use, with Unity's semantics (Quaternion
// * Vector3 rotates as Unity does), so that they compile and run under Debian's Mono. Only for
// tests: in Unity the real UnityEngine is used.
using System;

namespace UnityEngine
{
    public struct Vector3
    {
        public float x, y, z;
        public Vector3(float x, float y, float z) { this.x = x; this.y = y; this.z = z; }
        public static Vector3 operator -(Vector3 a, Vector3 b) { return new Vector3(a.x - b.x, a.y - b.y, a.z - b.z); }
        public float magnitude { get { return (float)Math.Sqrt(x * x + y * y + z * z); } }
        public static Vector3 one { get { return new Vector3(1, 1, 1); } }
        public static Vector3 operator *(Vector3 a, float s) { return new Vector3(a.x * s, a.y * s, a.z * s); }
        public override string ToString() { return "(" + x + ", " + y + ", " + z + ")"; }
    }

    public struct Quaternion
    {
        public float x, y, z, w;
        public Quaternion(float x, float y, float z, float w) { this.x = x; this.y = y; this.z = z; this.w = w; }
        public static Quaternion identity { get { return new Quaternion(0, 0, 0, 1); } }
        // Unity's rotation of a point (the same formula as UnityEngine.Quaternion.operator*).
        public static Vector3 operator *(Quaternion r, Vector3 p)
        {
            float x = r.x * 2, y = r.y * 2, z = r.z * 2;
            float xx = r.x * x, yy = r.y * y, zz = r.z * z, xy = r.x * y, xz = r.x * z, yz = r.y * z;
            float wx = r.w * x, wy = r.w * y, wz = r.w * z;
            return new Vector3((1 - (yy + zz)) * p.x + (xy - wz) * p.y + (xz + wy) * p.z,
                               (xy + wz) * p.x + (1 - (xx + zz)) * p.y + (yz - wx) * p.z,
                               (xz - wy) * p.x + (yz + wx) * p.y + (1 - (xx + yy)) * p.z);
        }
    }

    public class Object { }
    public class Component : Object
    {
        Transform t;
        public Transform transform { get { if (t == null) t = this as Transform ?? new Transform(); return t; } }
    }
    public class Transform : Component
    {
        public Vector3 position, localScale = Vector3.one;
        public Quaternion rotation = Quaternion.identity;
        public Transform parent;
        public void SetParent(Transform p, bool worldPositionStays) { parent = p; }
    }
    public class Behaviour : Component { public bool enabled = true; }
    public class MonoBehaviour : Behaviour { }
    public enum PrimitiveType { Sphere, Capsule, Cylinder, Cube, Plane, Quad }
    public class GameObject : Object
    {
        public Transform transform = new Transform();
        public static GameObject CreatePrimitive(PrimitiveType t) { return new GameObject(); }
    }
    public static class Application
    {
        public static string streamingAssetsPath = "StreamingAssets";
    }
    public static class Debug
    {
        public static void LogError(object m) { Console.Error.WriteLine(m); }
    }
    [AttributeUsage(AttributeTargets.Field)]
    public class TooltipAttribute : Attribute { public TooltipAttribute(string t) { } }
}
