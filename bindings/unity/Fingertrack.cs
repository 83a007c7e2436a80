// Unity P/Invoke binding for libfingertrack (the C API in include/fingertrack/fingertrack.h).
// Put libfingertrack.so (Linux), fingertrack.dll (Windows) or libfingertrack.dylib (macOS)
// under Assets/Plugins and this file anywhere under Assets. See docs/unity.md.
using System;
using System.Runtime.InteropServices;
using UnityEngine;

namespace Fingertrack
{
    [StructLayout(LayoutKind.Sequential)]
    public struct Options
    {
        public int leftHand;          // 0 right, 1 left
        public float scale;           // hand scale (m); 0: the model's default, adapted online
        public int smoothing;         // 1: One Euro filter
        [MarshalAs(UnmanagedType.ByValArray, SizeConst = 4)] public float[] mountXyzw;
        [MarshalAs(UnmanagedType.ByValArray, SizeConst = 3)] public float[] mountT;
    }

    [StructLayout(LayoutKind.Sequential)]
    public struct Frame
    {
        [MarshalAs(UnmanagedType.ByValArray, SizeConst = 60)] public float[] joints;
        [MarshalAs(UnmanagedType.ByValArray, SizeConst = 5)] public float[] confidence;
        [MarshalAs(UnmanagedType.ByValArray, SizeConst = 5)] public uint[] fingerFlags;
        public uint flags;
        [MarshalAs(UnmanagedType.ByValArray, SizeConst = 60)] public float[] centres;  // joint centres (the skeleton's)
        public int hasCentres;                                                          // 1: the model predicts them
    }

    public static class Native
    {
        const string Lib = "fingertrack";
        public const int Version = (0 << 16) | (2 << 8) | 0;  // FT_VERSION of the header this file matches
        [DllImport(Lib)] public static extern int ft_check_version(int headerVersion);
        [DllImport(Lib)] static extern IntPtr ft_last_error();
        [DllImport(Lib)] public static extern void ft_default_options(ref Options o);
        [DllImport(Lib)] public static extern int ft_tracker_create(string modelDir, ref Options o, out IntPtr tracker);
        [DllImport(Lib)] public static extern void ft_tracker_free(IntPtr tracker);
        [DllImport(Lib)] public static extern int ft_tracker_process(IntPtr tracker, double time, int bodyValid, float[] bodyPosition,
                                                                     float[] bodyXyzw, float[] markers, int markerCount, ref Frame frame);
        public static string LastError() => Marshal.PtrToStringAnsi(ft_last_error());
    }

    /// One tracked hand. Feed it Motive's frames (metres, Motive's right-handed y-up world);
    /// read Joints in Unity's left-handed world (z flipped).
    public sealed class HandTracker : IDisposable
    {
        IntPtr handle;
        Frame frame = new Frame { joints = new float[60], confidence = new float[5], fingerFlags = new uint[5], centres = new float[60] };
        public readonly Vector3[] Joints = new Vector3[20];   // skin markers
        public readonly Vector3[] Centres = new Vector3[20];  // joint centres (equal to Joints when the model has none)
        public bool HasCentres => frame.hasCentres != 0;

        public HandTracker(string modelDir, bool leftHand)
        {
            if (Native.ft_check_version(Native.Version) != 0) throw new Exception(Native.LastError());
            var o = new Options { mountXyzw = new float[4], mountT = new float[3] };
            Native.ft_default_options(ref o);
            o.mountXyzw = new float[4];
            o.mountT = new float[3];
            o.leftHand = leftHand ? 1 : 0;
            if (Native.ft_tracker_create(modelDir, ref o, out handle) != 0) throw new Exception(Native.LastError());
        }

        public uint Process(double time, bool bodyValid, float[] bodyPosition, float[] bodyXyzw, float[] markers, int count)
        {
            if (Native.ft_tracker_process(handle, time, bodyValid ? 1 : 0, bodyPosition, bodyXyzw, markers, count, ref frame) != 0)
                throw new Exception(Native.LastError());
            for (int j = 0; j < 20; ++j)  // right-handed (Motive) to left-handed (Unity): flip z
            {
                Joints[j] = new Vector3(frame.joints[3 * j], frame.joints[3 * j + 1], -frame.joints[3 * j + 2]);
                Centres[j] = new Vector3(frame.centres[3 * j], frame.centres[3 * j + 1], -frame.centres[3 * j + 2]);
            }
            return frame.flags;
        }

        public float Confidence(int finger) => frame.confidence[finger];

        public void Dispose()
        {
            if (handle != IntPtr.Zero) Native.ft_tracker_free(handle);
            handle = IntPtr.Zero;
        }
    }
}
