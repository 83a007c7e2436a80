// The Unity binding (bindings/unity/com.fingertrack.hand) under Debian's Mono, against the
// built libfingertrack: blittable structs that match the C header, Unity axes identical to
// OptiTrack's Unity plugin on a known pose, no allocation per frame (counted), trackers on one
// shared model, and the sample MonoBehaviour driving its spheres.
//   mono test_binding.exe MODEL_DIR      (libfingertrack.so on LD_LIBRARY_PATH)
using System;
using System.Runtime.InteropServices;
using Fingertrack;
using UnityEngine;

static class TestBinding
{
    static int failures = 0;
    static void Check(bool ok, string what)
    {
        if (!ok) { Console.Error.WriteLine("FAIL: " + what); ++failures; }
    }
    static bool Near(float a, float b, float tol) { return Math.Abs(a - b) <= tol; }
    static bool Near(Vector3 a, Vector3 b, float tol) { return (a - b).magnitude <= tol; }

    // The fingertips and rigid body of tests/runtime/test_c_api.c (Motive's frame).
    static readonly float[] Pos = { 0.1f, 1.0f, 0.0f };
    static readonly float[] Rot = { 0, 0, 0, 1 };
    static readonly float[] Tips = { 0.06f, 0.95f, -0.08f, 0.14f, 0.97f, -0.03f, 0.15f, 0.97f, 0.0f, 0.14f, 0.97f, 0.02f, 0.12f, 0.97f, 0.045f };

    static unsafe int Main(string[] args)
    {
        string modelDir = args[0];
        // Layout: the structs are blittable and as large as the C ones (ft_options
        // 4 * (3 + 4 + 3) = 40 bytes, ft_frame 4 * (60 + 5 + 5 + 1 + 60 + 1) = 528).
        Check(sizeof(Options) == 40, "Options is " + sizeof(Options) + " bytes, ft_options 40");
        Check(sizeof(Frame) == 528, "Frame is " + sizeof(Frame) + " bytes, ft_frame 528");
        Check(Native.ft_check_version(Native.Version) == 0, "ft_check_version: " + Native.LastError());
        Check(Native.ft_version() >> 8 == Native.Version >> 8, "library version " + Native.ft_version() + " vs binding " + Native.Version);

        // Axes on a known pose: Motive's body at (0.1, 1.2, 0.3), turned +90° about y. OptiTrack's
        // Unity plugin gives position (-0.1, 1.2, 0.3) and rotation (-qx, qy, qz, -qw) =
        // (0, 0.7071, 0, -0.7071); in Unity that rotation takes the mirrored x axis (-1, 0, 0) to
        // the mirror of where Motive's takes (1, 0, 0): (0, 0, -1).
        float s = (float)Math.Sqrt(0.5);
        Vector3 p = Axes.Position(0.1f, 1.2f, 0.3f);
        Quaternion q = Axes.Rotation(0, s, 0, s);
        Check(Near(p, new Vector3(-0.1f, 1.2f, 0.3f), 1e-7f), "position " + p);
        Check(q.x == 0 && Near(q.y, s, 1e-7f) && q.z == 0 && Near(q.w, -s, 1e-7f), "rotation as OptiTrack's plugin gives it");
        Check(Near(q * new Vector3(-1, 0, 0), new Vector3(0, 0, -1), 1e-6f), "rotated axis " + (q * new Vector3(-1, 0, 0)));

        using (var model = new Model(modelDir))
        using (var a = new HandTracker(model, false))
        using (var b = new HandTracker(model, false))
        {
            // The default model is not adapted to anyone: no hand, its joints the networks'.
            Check(!model.HasHand && !a.KinematicFit, "the default model has no fitted hand");
            bool refused = false;
            try { a.KinematicFit = true; } catch (InvalidOperationException e) { refused = e.Message.Contains("no fitted hand"); }
            Check(refused, "the kinematic fit refused without a hand, saying why");
            // The labeller in five orders (0.6): one by default, another count refused, both trackers on five.
            Check(a.LabellerOrders == 1, "one labeller order by default, not " + a.LabellerOrders);
            bool refusedOrders = false;
            try { a.LabellerOrders = 3; } catch (InvalidOperationException e) { refusedOrders = e.Message.Contains("must be 1 or 5"); }
            Check(refusedOrders, "three labeller orders refused, saying why");
            a.LabellerOrders = 5;
            b.LabellerOrders = 5;
            Check(a.LabellerOrders == 5 && b.LabellerOrders == 5, "five labeller orders set");
            // Motive input to one tracker, the same frames as OptiTrack's plugin shows them to the
            // other: the same hand, Unity's coordinates out.
            var bodyU = Axes.Position(Pos[0], Pos[1], Pos[2]);
            var rotU = Axes.Rotation(Rot[0], Rot[1], Rot[2], Rot[3]);
            var tipsU = new Vector3[5];
            for (int i = 0; i < 5; ++i) tipsU[i] = Axes.Position(Tips[3 * i], Tips[3 * i + 1], Tips[3 * i + 2]);
            uint fa = 0, fb = 0;
            for (int i = 0; i < 10; ++i)
            {
                fa = a.ProcessMotive(i / 240.0, true, Pos, Rot, Tips, 5);
                fb = b.ProcessUnity(i / 240.0, true, bodyU, rotU, tipsU, 5);
            }
            Check((fa & Native.FlagNotInitialised) == 0, "tracker not initialised after 10 frames");
            Check(fa == fb, "flags differ between Motive and Unity input");
            for (int j = 0; j < 20; ++j)
            {
                Check(Near(a.Joints[j], b.Joints[j], 1e-6f), "joint " + j + ": " + a.Joints[j] + " vs " + b.Joints[j]);
                Check(Near(a.Centres[j], b.Centres[j], 1e-6f), "centre " + j);
                var ra = a.BoneRotations[j];
                var rb = b.BoneRotations[j];
                Check(Near(ra.x, rb.x, 1e-5f) && Near(ra.w, rb.w, 1e-5f), "bone rotation " + j);
                Check(Near(ra.x * ra.x + ra.y * ra.y + ra.z * ra.z + ra.w * ra.w, 1, 1e-4f), "unit bone rotation " + j);
            }
            // The thumb tip comes back where it was given, mirrored: (-0.06, 0.95, -0.08).
            Check(Near(a.Joints[3], new Vector3(-0.06f, 0.95f, -0.08f), 1e-6f), "thumb tip " + a.Joints[3]);
            // Converted as the plugin converts every Motive frame, the bone's local x is mirrored
            // too: in Unity the bone runs along local -x (Index_MCP -> Index_PIP).
            var along = a.BoneRotations[4] * new Vector3(-1, 0, 0);
            var bone = a.Centres[5] - a.Centres[4];
            float cos = (along.x * bone.x + along.y * bone.y + along.z * bone.z) / (along.magnitude * bone.magnitude);
            Check(Near(cos, 1, 1e-4f), "Index_MCP rotation's -x along the bone in Unity: cos " + cos);

            // No allocation per frame: 10,000 frames through each entry point.
            long before = GC.GetAllocatedBytesForCurrentThread();
            for (int i = 0; i < 10000; ++i)
            {
                a.ProcessMotive(1 + i / 240.0, true, Pos, Rot, Tips, 5);
                b.ProcessUnity(1 + i / 240.0, true, bodyU, rotU, tipsU, 5);
                a.Confidence(i % 5);
            }
            long allocated = GC.GetAllocatedBytesForCurrentThread() - before;
            Console.WriteLine("20,000 frames: " + allocated + " bytes allocated");
            Check(allocated == 0, allocated + " bytes allocated in 20,000 frames");

            // Errors come back as exceptions with the library's message.
            try { a.ProcessMotive(0, true, Pos, Rot, Tips, 6); Check(false, "6 markers from 15 floats accepted"); }
            catch (ArgumentException) { }
            try { new Model("/nonexistent/model"); Check(false, "a missing model loaded"); }
            catch (InvalidOperationException e) { Check(e.Message.Contains("/nonexistent/model"), "error names the directory: " + e.Message); }
        }

        // The sample drives its spheres from fed frames.
        Application.streamingAssetsPath = System.IO.Path.GetDirectoryName(modelDir.TrimEnd('/'));
        var sample = new HandSpheres();
        sample.modelDirectory = System.IO.Path.GetFileName(modelDir.TrimEnd('/'));
        typeof(HandSpheres).GetMethod("Start", System.Reflection.BindingFlags.NonPublic | System.Reflection.BindingFlags.Instance).Invoke(sample, null);
        var tips = new Vector3[5];
        for (int i = 0; i < 5; ++i) tips[i] = Axes.Position(Tips[3 * i], Tips[3 * i + 1], Tips[3 * i + 2]);
        for (int i = 0; i < 10; ++i) sample.Feed(i / 240.0, true, Axes.Position(Pos[0], Pos[1], Pos[2]), Axes.Rotation(0, 0, 0, 1), tips, 5);
        typeof(HandSpheres).GetMethod("OnDestroy", System.Reflection.BindingFlags.NonPublic | System.Reflection.BindingFlags.Instance).Invoke(sample, null);
        var field = typeof(HandSpheres).GetField("spheres", System.Reflection.BindingFlags.NonPublic | System.Reflection.BindingFlags.Instance);
        var spheres = (Transform[])field.GetValue(sample);
        Check(Near(spheres[3].position.x, -0.06f, 0.02f), "sample's thumb tip sphere at " + spheres[3].position);

        Console.WriteLine(failures == 0 ? "unity binding: all checks passed" : failures + " checks failed");
        return failures == 0 ? 0 : 1;
    }
}
