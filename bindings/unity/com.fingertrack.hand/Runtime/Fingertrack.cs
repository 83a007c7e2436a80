// Unity binding of libfingertrack (the C API of include/fingertrack/fingertrack.h) through
// P/Invoke. The structs are blittable (fixed buffers, no managed arrays): a call passes
// pointers and copies nothing, and HandTracker.Process* allocates nothing per frame
// (tests/unity/test_binding.cs counts). Coordinates: Motive's right-handed y-up world inside,
// Unity's left-handed world outside, converted as OptiTrack's Unity plugin converts
// (position (-x, y, z), rotation (-qx, qy, qz, -qw)). See docs/unity.md.
using System;
using System.Runtime.InteropServices;
using System.Text;
using UnityEngine;

namespace Fingertrack
{
    /// ft_options.
    [StructLayout(LayoutKind.Sequential)]
    public unsafe struct Options
    {
        public int leftHand;             // 0 right, 1 left
        public float scale;              // hand scale (m); 0: the model's default, adapted online
        public int smoothing;            // 1: One Euro filter
        public fixed float mountXyzw[4]; // hand_T_body rotation (x y z w); all 0: identity
        public fixed float mountT[3];    // its translation (m)
    }

    /// ft_frame: what a tracker gives for one mocap frame (Motive's frame).
    [StructLayout(LayoutKind.Sequential)]
    public unsafe struct Frame
    {
        public fixed float joints[60];      // 20 skin markers, x y z
        public fixed float confidence[5];   // per finger, 0..1
        public fixed uint fingerFlags[5];
        public uint flags;
        public fixed float centres[60];     // 20 joint centres (the skeleton's)
        public int hasCentres;              // 1: the model predicts them
    }

    /// The C API, one to one.
    public static unsafe class Native
    {
        const string Lib = "fingertrack";
        /// FT_VERSION of the header this file matches.
        public const int Version = (0 << 16) | (6 << 8) | 0;
        public const uint FlagBodyLost = 1, FlagBodyJump = 2, FlagTipOccluded = 4, FlagExtraCandidates = 8,
                          FlagLowConfidence = 16, FlagOutOfRange = 32, FlagNotInitialised = 64, FlagFromHistory = 128;

        [DllImport(Lib)] public static extern int ft_version();
        [DllImport(Lib)] public static extern int ft_check_version(int headerVersion);
        [DllImport(Lib)] static extern IntPtr ft_last_error();
        [DllImport(Lib)] public static extern void ft_default_options(Options* o);
        [DllImport(Lib)] public static extern int ft_model_load(byte* modelDirUtf8, out IntPtr model);
        [DllImport(Lib)] public static extern void ft_model_free(IntPtr model);
        [DllImport(Lib)] public static extern int ft_tracker_create_with_model(IntPtr model, Options* o, out IntPtr tracker);
        [DllImport(Lib)] public static extern void ft_tracker_free(IntPtr tracker);
        [DllImport(Lib)] public static extern int ft_tracker_process(IntPtr tracker, double time, int bodyValid, float* bodyPosition,
                                                                     float* bodyXyzw, float* markers, int markerCount, Frame* frame);
        [DllImport(Lib)] public static extern int ft_tracker_reset(IntPtr tracker);
        [DllImport(Lib)] public static extern int ft_bone_rotations(float* joints, int leftHand, float* outXyzw);
        [DllImport(Lib)] public static extern int ft_model_has_hand(IntPtr model);
        [DllImport(Lib)] public static extern int ft_model_calibration(IntPtr model, Options* o);
        [DllImport(Lib)] public static extern int ft_tracker_set_kinematic_fit(IntPtr tracker, int on);
        [DllImport(Lib)] public static extern int ft_tracker_kinematic_fit(IntPtr tracker);
        [DllImport(Lib)] public static extern int ft_tracker_set_labeller_orders(IntPtr tracker, int orders);
        [DllImport(Lib)] public static extern int ft_tracker_labeller_orders(IntPtr tracker);

        /// The calling thread's last error (UTF-8).
        public static string LastError()
        {
            IntPtr p = ft_last_error();
            if (p == IntPtr.Zero) return "";
            int n = 0;
            while (Marshal.ReadByte(p, n) != 0) ++n;
            byte[] b = new byte[n];
            Marshal.Copy(p, b, 0, n);
            return Encoding.UTF8.GetString(b);
        }

        internal static void Check(int status, string what)
        {
            if (status != 0) throw new InvalidOperationException(what + ": " + LastError());
        }
    }

    /// Motive (right-handed, y up) to Unity (left-handed, y up) and back: the conversion of
    /// OptiTrack's Unity plugin. Each is its own inverse.
    public static class Axes
    {
        public static Vector3 Position(float x, float y, float z) { return new Vector3(-x, y, z); }
        public static Quaternion Rotation(float qx, float qy, float qz, float qw) { return new Quaternion(-qx, qy, qz, -qw); }
    }

    /// A model directory (model.json and its networks) loaded once; any number of HandTrackers
    /// share it. Trackers keep it alive: Dispose whenever.
    public sealed class Model : IDisposable
    {
        internal IntPtr handle;
        public unsafe Model(string modelDir)
        {
            Native.Check(Native.ft_check_version(Native.Version), "fingertrack version");
            byte[] dir = Encoding.UTF8.GetBytes(modelDir + "\0");
            fixed (byte* d = dir) Native.Check(Native.ft_model_load(d, out handle), "ft_model_load " + modelDir);
        }
        /// An adapted model (fingertrack adapt): it holds its person's hand (hand.json).
        public bool HasHand { get { return Native.ft_model_has_hand(handle) != 0; } }
        public void Dispose()
        {
            if (handle != IntPtr.Zero) Native.ft_model_free(handle);
            handle = IntPtr.Zero;
        }
    }

    /// One tracked hand: feed it each mocap frame, read its joints. Buffers are made once here;
    /// Process* allocate nothing.
    public sealed unsafe class HandTracker : IDisposable
    {
        public const int MaxMarkers = 256;
        IntPtr handle;
        Frame frame;
        readonly bool left;
        readonly float[] markersMotive = new float[3 * MaxMarkers];  // Unity input converted back
        readonly float[] rotations = new float[80];
        /// Skin markers, joint centres (equal to Joints when the model has none) and the bones'
        /// rotations (x along the bone, y dorsal; from Centres), in Unity's world.
        public readonly Vector3[] Joints = new Vector3[20];
        public readonly Vector3[] Centres = new Vector3[20];
        public readonly Quaternion[] BoneRotations = new Quaternion[20];
        public bool HasCentres { get { return frame.hasCentres != 0; } }
        public uint Flags { get { return frame.flags; } }
        public float Confidence(int finger) { fixed (Frame* f = &frame) return f->confidence[finger]; }
        public uint FingerFlags(int finger) { fixed (Frame* f = &frame) return f->fingerFlags[finger]; }

        /// A tracker on a shared model; scale 0 lets it estimate the hand's size online (or
        /// takes the calibration's). The model directory's calibration.json (the rigid body's
        /// mounting and the hand's scale, as solve and serve read it) is used when it has one;
        /// an adapted model's joints are then fitted onto its person's hand (KinematicFit).
        public HandTracker(Model model, bool leftHand, float scale = 0, bool smoothing = false)
        {
            left = leftHand;
            Options o;
            Native.ft_default_options(&o);
            Options c;
            Native.ft_default_options(&c);
            c.leftHand = leftHand ? 1 : 0;
            if (Native.ft_model_calibration(model.handle, &c) == 0)
            {
                if (c.leftHand != (leftHand ? 1 : 0))
                    throw new InvalidOperationException("the model's calibration.json is of a " + (c.leftHand != 0 ? "left" : "right") + " hand");
                o = c;
            }
            o.leftHand = leftHand ? 1 : 0;
            if (scale > 0) o.scale = scale;
            o.smoothing = smoothing ? 1 : 0;
            Native.Check(Native.ft_tracker_create_with_model(model.handle, &o, out handle), "ft_tracker_create_with_model");
        }

        /// Whether the joints are fitted onto an adapted model's hand (on by default for one).
        public bool KinematicFit
        {
            get { return Native.ft_tracker_kinematic_fit(handle) != 0; }
            set { Native.Check(Native.ft_tracker_set_kinematic_fit(handle, value ? 1 : 0), "ft_tracker_set_kinematic_fit"); }
        }

        /// How many orders of the markers the labeller sees: 1 (the default) or 5, labels that do
        /// not depend on the markers' order (docs/real-hands.md); setting it starts the tracker afresh.
        public int LabellerOrders
        {
            get { return Native.ft_tracker_labeller_orders(handle); }
            set { Native.Check(Native.ft_tracker_set_labeller_orders(handle, value), "ft_tracker_set_labeller_orders"); }
        }

        /// One frame in Motive's coordinates (metres): the rigid body (position x y z, rotation
        /// x y z w) and count unlabelled markers (x y z each). Returns the frame's flags.
        public uint ProcessMotive(double time, bool bodyValid, float[] bodyPosition, float[] bodyXyzw, float[] markers, int count)
        {
            if (count < 0 || count * 3 > markers.Length) throw new ArgumentException("count " + count + " exceeds the markers given");
            fixed (float* p = bodyPosition, q = bodyXyzw, m = markers)
            fixed (Frame* f = &frame)
                Native.Check(Native.ft_tracker_process(handle, time, bodyValid ? 1 : 0, p, q, m, count, f), "ft_tracker_process");
            Publish();
            return frame.flags;
        }

        /// One frame in Unity's coordinates, as OptiTrack's Unity plugin delivers them (its
        /// rigid body's pose and unlabelled markers); at most MaxMarkers markers are used.
        public uint ProcessUnity(double time, bool bodyValid, Vector3 bodyPosition, Quaternion bodyRotation, Vector3[] markers, int count)
        {
            if (count < 0 || count > markers.Length) throw new ArgumentException("count " + count + " exceeds the markers given");
            if (count > MaxMarkers) count = MaxMarkers;
            for (int i = 0; i < count; ++i)
            {
                markersMotive[3 * i] = -markers[i].x;
                markersMotive[3 * i + 1] = markers[i].y;
                markersMotive[3 * i + 2] = markers[i].z;
            }
            float* p = stackalloc float[3];
            float* q = stackalloc float[4];
            p[0] = -bodyPosition.x; p[1] = bodyPosition.y; p[2] = bodyPosition.z;
            q[0] = -bodyRotation.x; q[1] = bodyRotation.y; q[2] = bodyRotation.z; q[3] = -bodyRotation.w;
            fixed (float* m = markersMotive)
            fixed (Frame* f = &frame)
                Native.Check(Native.ft_tracker_process(handle, time, bodyValid ? 1 : 0, p, q, m, count, f), "ft_tracker_process");
            Publish();
            return frame.flags;
        }

        void Publish()
        {
            fixed (Frame* f = &frame)
            fixed (float* r = rotations)
            {
                Native.ft_bone_rotations(f->centres, left ? 1 : 0, r);
                for (int j = 0; j < 20; ++j)
                {
                    Joints[j] = Axes.Position(f->joints[3 * j], f->joints[3 * j + 1], f->joints[3 * j + 2]);
                    Centres[j] = Axes.Position(f->centres[3 * j], f->centres[3 * j + 1], f->centres[3 * j + 2]);
                    BoneRotations[j] = Axes.Rotation(r[4 * j], r[4 * j + 1], r[4 * j + 2], r[4 * j + 3]);
                }
            }
        }

        public void Reset() { Native.Check(Native.ft_tracker_reset(handle), "ft_tracker_reset"); }

        public void Dispose()
        {
            if (handle != IntPtr.Zero) Native.ft_tracker_free(handle);
            handle = IntPtr.Zero;
        }
    }
}
