// Sample: the paper's abstract hand as 20 spheres, driven by a fingertrack HandTracker.
// Give it each mocap frame from your source, in Unity's coordinates, e.g. from OptiTrack's
// Unity plugin (OptitrackStreamingClient: the hand's rigid body state and the unlabelled
// markers of the latest frame) with Feed(...). Spheres follow the joint centres; each sphere's
// rotation is its bone's (x along the bone, y to the back of the hand).
using Fingertrack;
using UnityEngine;

public class HandSpheres : MonoBehaviour
{
    [Tooltip("Model directory (model.json and its .onnx networks), relative to StreamingAssets")]
    public string modelDirectory = "fingertrack-model";
    public bool leftHand = false;
    [Tooltip("Sphere diameter in metres")]
    public float sphereSize = 0.012f;

    Model model;
    HandTracker tracker;
    readonly Transform[] spheres = new Transform[20];

    void Start()
    {
        model = new Model(Application.streamingAssetsPath + "/" + modelDirectory);
        tracker = new HandTracker(model, leftHand);
        for (int j = 0; j < 20; ++j)
        {
            var s = GameObject.CreatePrimitive(PrimitiveType.Sphere).transform;
            s.SetParent(transform, false);
            s.localScale = Vector3.one * sphereSize;
            spheres[j] = s;
        }
    }

    /// One mocap frame: the hand's rigid body and the unlabelled markers (Unity coordinates,
    /// metres, as OptiTrack's plugin gives them). Allocates nothing.
    public void Feed(double time, bool bodyTracked, Vector3 bodyPosition, Quaternion bodyRotation, Vector3[] markers, int count)
    {
        uint flags = tracker.ProcessUnity(time, bodyTracked, bodyPosition, bodyRotation, markers, count);
        if ((flags & Native.FlagNotInitialised) != 0) return;
        for (int j = 0; j < 20; ++j)
        {
            spheres[j].position = tracker.Centres[j];
            spheres[j].rotation = tracker.BoneRotations[j];
        }
    }

    void OnDestroy()
    {
        if (tracker != null) tracker.Dispose();
        if (model != null) model.Dispose();
    }
}
